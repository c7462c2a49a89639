//! Users and API tokens. A token is `rs_` followed by 32 random bytes in hex; only its
//! SHA-256 (hex) is stored, so a copy of the database does not hand out working tokens.
//!
//! A user may hold several named tokens, each with a role (`user`: the user's own rights;
//! `worker`: the lease routes only), an optional expiry, and a last-use time. Revoking keeps
//! the row (for the listing and the audit log) and sets `revoked_at`; disabling a user keeps
//! their jobs and tokens but makes every token of theirs fail to authenticate.

use rand::RngCore;
use sha2::{Digest, Sha256};
use sqlx::Row;

use crate::db::{now_ms, NOW_SQL};
use crate::{QuotaExceeded, QuotaKind, Store, StoreError};

/// What a token may do beyond authenticating.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TokenRole {
    /// The user's own rights (admin or member).
    User,
    /// The lease routes only (a remote worker's token).
    Worker,
}

impl TokenRole {
    /// "user" or "worker".
    pub fn as_str(&self) -> &'static str {
        match self {
            TokenRole::User => "user",
            TokenRole::Worker => "worker",
        }
    }

    /// Parses [`TokenRole::as_str`]'s form.
    pub fn parse(s: &str) -> Option<TokenRole> {
        match s {
            "user" => Some(TokenRole::User),
            "worker" => Some(TokenRole::Worker),
            _ => None,
        }
    }
}

/// Who a valid token stands for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Identity {
    /// The token's user (enabled).
    pub user: User,
    /// The token's id (its public handle).
    pub token_id: i64,
    /// The token's role.
    pub role: TokenRole,
    /// Unix milliseconds of its last recorded use.
    pub last_used_ms: Option<i64>,
    /// Unix milliseconds of its expiry, if it has one.
    pub expires_at_ms: Option<i64>,
    /// A pool token: leases the points of every user's jobs (else only its user's).
    pub pool: bool,
    /// Its user was caught reporting a wrong result: no token of theirs may lease.
    pub caught: bool,
}

/// A token as listings show it (never its text or hash).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TokenInfo {
    /// Its id.
    pub id: i64,
    /// Its name, unique per user.
    pub name: String,
    /// Its role.
    pub role: TokenRole,
    /// Its user's name.
    pub user: String,
    /// Its user's id.
    pub user_id: i64,
    /// RFC 3339 UTC.
    pub created_at: String,
    /// RFC 3339 UTC, if it expires.
    pub expires_at: Option<String>,
    /// Whether the expiry has passed.
    pub expired: bool,
    /// RFC 3339 UTC of the last use (recorded at most once a minute), if used.
    pub last_used_at: Option<String>,
    /// RFC 3339 UTC, if revoked.
    pub revoked_at: Option<String>,
    /// RFC 3339 UTC, if the server disabled it after a failed verification
    /// ([`Store::reject_reporter`]).
    pub disabled_at: Option<String>,
    /// A pool token (admin-granted; [`Store::set_token_pool`]): leases every user's jobs.
    pub pool: bool,
}

impl TokenInfo {
    /// Its state as listings show it: `revoked`, `disabled` (by a failed verification),
    /// `expired` or `active`, the first that applies.
    pub fn state(&self) -> &'static str {
        if self.revoked_at.is_some() {
            "revoked"
        } else if self.disabled_at.is_some() {
            "disabled"
        } else if self.expired {
            "expired"
        } else {
            "active"
        }
    }
}

/// A user as listings show it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UserInfo {
    /// The user.
    pub user: User,
    /// RFC 3339 UTC.
    pub created_at: String,
    /// RFC 3339 UTC, if disabled.
    pub disabled_at: Option<String>,
    /// RFC 3339 UTC, if a result one of their workers reported failed a spot check: none of
    /// their tokens leases until an admin enables them ([`Store::reject_reporter`]).
    pub caught_at: Option<String>,
}

/// A user.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct User {
    /// Database id.
    pub id: i64,
    /// Unique name.
    pub name: String,
    /// May change any job.
    pub admin: bool,
}

/// The prefix of every API token.
pub const TOKEN_PREFIX: &str = "rs_";

/// The most characters of a user or token name.
pub const MAX_NAME_CHARS: usize = 64;

/// A new random token.
fn new_token() -> String {
    let mut bytes = [0u8; 32];
    rand::rngs::OsRng.fill_bytes(&mut bytes);
    format!("{TOKEN_PREFIX}{}", hex::encode(bytes))
}

/// The stored form of a token: SHA-256 of its text, hex.
pub fn token_hash(token: &str) -> String {
    hex::encode(Sha256::digest(token.as_bytes()))
}

/// A user or token name: 1 to [`MAX_NAME_CHARS`] characters of letters, digits, `.`, `_`, `-`
/// (they appear in URLs, worker names and log lines).
pub fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name.chars().count() <= MAX_NAME_CHARS
        && name
            .chars()
            .all(|c| c.is_alphanumeric() || matches!(c, '.' | '_' | '-'))
}

fn user_from_row(row: &sqlx::sqlite::SqliteRow) -> Result<User, sqlx::Error> {
    Ok(User {
        id: row.try_get("id")?,
        name: row.try_get("name")?,
        admin: row.try_get::<i64, _>("admin")? != 0,
    })
}

fn user_info_from_row(row: &sqlx::sqlite::SqliteRow) -> Result<UserInfo, sqlx::Error> {
    Ok(UserInfo {
        user: user_from_row(row)?,
        created_at: row.try_get("created_at")?,
        disabled_at: row.try_get("disabled_at")?,
        caught_at: row.try_get("caught_at")?,
    })
}

/// RFC 3339 UTC (milliseconds) of unix milliseconds `col`, in SQL.
fn ms_to_text(col: &str) -> String {
    format!("strftime('%Y-%m-%dT%H:%M:%fZ', {col} / 1000.0, 'unixepoch')")
}

fn token_select() -> String {
    format!(
        "SELECT t.id, t.name, t.role, u.name AS user_name, t.user_id, t.created_at, \
         t.expires_at, {} AS expires_text, {} AS last_used_text, t.revoked_at, \
         t.disabled_at, t.pool \
         FROM tokens t JOIN users u ON u.id = t.user_id",
        ms_to_text("t.expires_at"),
        ms_to_text("t.last_used_at"),
    )
}

fn token_from_row(row: &sqlx::sqlite::SqliteRow) -> Result<TokenInfo, StoreError> {
    let role: String = row.try_get("role")?;
    let expires_ms: Option<i64> = row.try_get("expires_at")?;
    Ok(TokenInfo {
        id: row.try_get("id")?,
        name: row.try_get("name")?,
        role: TokenRole::parse(&role)
            .ok_or_else(|| StoreError::Corrupt(format!("token role {role:?}")))?,
        user: row.try_get("user_name")?,
        user_id: row.try_get("user_id")?,
        created_at: row.try_get("created_at")?,
        expires_at: row.try_get("expires_text")?,
        expired: expires_ms.is_some_and(|ms| ms <= now_ms()),
        last_used_at: row.try_get("last_used_text")?,
        revoked_at: row.try_get("revoked_at")?,
        disabled_at: row.try_get("disabled_at")?,
        pool: row.try_get::<i64, _>("pool")? != 0,
    })
}

fn unique_to_conflict(e: sqlx::Error, what: &str) -> StoreError {
    match &e {
        sqlx::Error::Database(d) if d.is_unique_violation() => {
            StoreError::Conflict(format!("{what} already exists"))
        }
        _ => StoreError::Database(e),
    }
}

/// Inserts a token row on the writer (inside `tx`); returns its id and the token text.
async fn insert_token(
    conn: &mut sqlx::SqliteConnection,
    user_id: i64,
    name: Option<&str>,
    role: TokenRole,
    expires_at_ms: Option<i64>,
) -> Result<(i64, String), StoreError> {
    let token = new_token();
    // The one writer serialises inserts, so max + 1 cannot be taken twice.
    let id: i64 = sqlx::query_scalar("SELECT COALESCE(MAX(id), 0) + 1 FROM tokens")
        .fetch_one(&mut *conn)
        .await?;
    let name = name.map_or_else(|| format!("token-{id}"), str::to_owned);
    sqlx::query(&format!(
        "INSERT INTO tokens (hash, user_id, created_at, id, name, role, expires_at) \
         VALUES (?, ?, {NOW_SQL}, ?, ?, ?, ?)"
    ))
    .bind(token_hash(&token))
    .bind(user_id)
    .bind(id)
    .bind(&name)
    .bind(role.as_str())
    .bind(expires_at_ms)
    .execute(&mut *conn)
    .await
    .map_err(|e| unique_to_conflict(e, &format!("a token named {name:?}")))?;
    Ok((id, token))
}

impl Store {
    /// Creates a user; returns it with its new API token (named `default`, role `user`; only
    /// the hash is stored). A name that is taken is a [`StoreError::Conflict`].
    pub async fn add_user(&self, name: &str, admin: bool) -> Result<(User, String), StoreError> {
        let mut tx = self.begin_write().await?;
        let id: i64 = sqlx::query_scalar(&format!(
            "INSERT INTO users (name, admin, created_at) VALUES (?, ?, {NOW_SQL}) RETURNING id"
        ))
        .bind(name)
        .bind(i64::from(admin))
        .fetch_one(&mut *tx)
        .await
        .map_err(|e| unique_to_conflict(e, &format!("user {name:?}")))?;
        let (_, token) = insert_token(&mut tx, id, Some("default"), TokenRole::User, None).await?;
        tx.commit().await?;
        Ok((
            User {
                id,
                name: name.to_owned(),
                admin,
            },
            token,
        ))
    }

    /// Issues another token (role `user`, no expiry, a generated name) for an existing user
    /// (NotFound if the user is gone).
    pub async fn add_token(&self, user_id: i64) -> Result<String, StoreError> {
        let (info, token) = self
            .create_token(user_id, None, TokenRole::User, None)
            .await?;
        debug_assert_eq!(info.user_id, user_id);
        Ok(token)
    }

    /// Issues a token for `user_id`: `name` (generated `token-N` when None; a name the user
    /// already has is a Conflict), `role`, and an expiry in unix milliseconds (None: never).
    /// Returns its listing and the token text, which is shown only now.
    pub async fn create_token(
        &self,
        user_id: i64,
        name: Option<&str>,
        role: TokenRole,
        expires_at_ms: Option<i64>,
    ) -> Result<(TokenInfo, String), StoreError> {
        self.create_token_within(user_id, name, role, expires_at_ms, None)
            .await
    }

    /// [`Store::create_token`] unless the user holds `max_active` tokens that authenticate
    /// already (not revoked, disabled or expired; None: no cap): then
    /// [`StoreError::QuotaExceeded`] ([`QuotaKind::ActiveTokens`]) and nothing is created.
    /// Counted and inserted in one write transaction, so concurrent requests cannot both
    /// take the last place. The cap keeps one user from holding tokens without end (each has
    /// its own request budget, and the token cache its own entry).
    pub async fn create_token_within(
        &self,
        user_id: i64,
        name: Option<&str>,
        role: TokenRole,
        expires_at_ms: Option<i64>,
        max_active: Option<u64>,
    ) -> Result<(TokenInfo, String), StoreError> {
        let mut tx = self.begin_write().await?;
        let exists: Option<i64> = sqlx::query_scalar("SELECT id FROM users WHERE id = ?")
            .bind(user_id)
            .fetch_optional(&mut *tx)
            .await?;
        if exists.is_none() {
            return Err(StoreError::NotFound);
        }
        if let Some(limit) = max_active {
            let active: i64 = sqlx::query_scalar(
                "SELECT COUNT(*) FROM tokens WHERE user_id = ? AND revoked_at IS NULL \
                 AND disabled_at IS NULL AND (expires_at IS NULL OR expires_at > ?)",
            )
            .bind(user_id)
            .bind(now_ms())
            .fetch_one(&mut *tx)
            .await?;
            let active = u64::try_from(active).unwrap_or(0);
            if active >= limit {
                return Err(StoreError::QuotaExceeded(QuotaExceeded {
                    kind: QuotaKind::ActiveTokens,
                    limit,
                    current: active,
                    requested: 1,
                }));
            }
        }
        let (id, token) = insert_token(&mut tx, user_id, name, role, expires_at_ms).await?;
        let row = sqlx::query(&format!("{} WHERE t.id = ?", token_select()))
            .bind(id)
            .fetch_one(&mut *tx)
            .await?;
        let info = token_from_row(&row)?;
        tx.commit().await?;
        Ok((info, token))
    }

    /// Revokes a token by its text; true if it existed and was not revoked yet.
    pub async fn revoke_token(&self, token: &str) -> Result<bool, StoreError> {
        let mut tx = self.begin_write().await?;
        let n = sqlx::query(&format!(
            "UPDATE tokens SET revoked_at = {NOW_SQL} WHERE hash = ? AND revoked_at IS NULL"
        ))
        .bind(token_hash(token))
        .execute(&mut *tx)
        .await?
        .rows_affected();
        tx.commit().await?;
        self.bump_auth_epoch();
        Ok(n > 0)
    }

    /// Revokes the token with this id: its listing after the change; NotFound if no token has
    /// that id (revoking a revoked token again changes nothing and is no error).
    pub async fn revoke_token_id(&self, id: i64) -> Result<TokenInfo, StoreError> {
        let mut tx = self.begin_write().await?;
        sqlx::query(&format!(
            "UPDATE tokens SET revoked_at = {NOW_SQL} WHERE id = ? AND revoked_at IS NULL"
        ))
        .bind(id)
        .execute(&mut *tx)
        .await?;
        let row = sqlx::query(&format!("{} WHERE t.id = ?", token_select()))
            .bind(id)
            .fetch_optional(&mut *tx)
            .await?
            .ok_or(StoreError::NotFound)?;
        let info = token_from_row(&row)?;
        tx.commit().await?;
        self.bump_auth_epoch();
        Ok(info)
    }

    /// A token's listing by id.
    pub async fn token(&self, id: i64) -> Result<Option<TokenInfo>, StoreError> {
        let row = sqlx::query(&format!("{} WHERE t.id = ?", token_select()))
            .bind(id)
            .fetch_optional(self.read_pool())
            .await?;
        row.as_ref().map(token_from_row).transpose()
    }

    /// The tokens of one user (by user id), or of everyone (None), by id.
    pub async fn tokens(&self, user_id: Option<i64>) -> Result<Vec<TokenInfo>, StoreError> {
        let rows = sqlx::query(&format!(
            "{} WHERE (?1 IS NULL OR t.user_id = ?1) ORDER BY t.id",
            token_select()
        ))
        .bind(user_id)
        .fetch_all(self.read_pool())
        .await?;
        rows.iter().map(token_from_row).collect()
    }

    /// The identity a token stands for: None when it names no token, or its token is revoked,
    /// expired or disabled by a failed verification ([`Store::reject_reporter`]), or its user is
    /// disabled (all of them a 401 to the API).
    pub async fn authenticate_token(&self, token: &str) -> Result<Option<Identity>, StoreError> {
        let row = sqlx::query(
            "SELECT u.id, u.name, u.admin, u.caught_at, t.id AS token_id, t.role, t.pool, \
               t.last_used_at, t.expires_at \
             FROM tokens t JOIN users u ON u.id = t.user_id \
             WHERE t.hash = ? AND t.revoked_at IS NULL AND t.disabled_at IS NULL \
             AND u.disabled_at IS NULL \
             AND (t.expires_at IS NULL OR t.expires_at > ?)",
        )
        .bind(token_hash(token))
        .bind(now_ms())
        .fetch_optional(self.read_pool())
        .await?;
        let Some(row) = row else { return Ok(None) };
        let role: String = row.try_get("role")?;
        Ok(Some(Identity {
            user: user_from_row(&row)?,
            token_id: row.try_get("token_id")?,
            role: TokenRole::parse(&role)
                .ok_or_else(|| StoreError::Corrupt(format!("token role {role:?}")))?,
            last_used_ms: row.try_get("last_used_at")?,
            expires_at_ms: row.try_get("expires_at")?,
            pool: row.try_get::<i64, _>("pool")? != 0,
            caught: row.try_get::<Option<String>, _>("caught_at")?.is_some(),
        }))
    }

    /// The user a token belongs to, if the token authenticates (whatever its role).
    pub async fn authenticate(&self, token: &str) -> Result<Option<User>, StoreError> {
        Ok(self.authenticate_token(token).await?.map(|i| i.user))
    }

    /// Makes the worker token `id` a pool token (`pool`: true), which leases the points of
    /// every user's jobs, or an ordinary one again: its listing after the change. Only worker
    /// tokens can be pool tokens (a Conflict otherwise); NotFound if no token has that id. An
    /// admin's decision: the caller checks.
    pub async fn set_token_pool(&self, id: i64, pool: bool) -> Result<TokenInfo, StoreError> {
        let mut tx = self.begin_write().await?;
        let row = sqlx::query(&format!("{} WHERE t.id = ?", token_select()))
            .bind(id)
            .fetch_optional(&mut *tx)
            .await?
            .ok_or(StoreError::NotFound)?;
        if token_from_row(&row)?.role != TokenRole::Worker {
            return Err(StoreError::Conflict(
                "only a worker token can be a pool token".into(),
            ));
        }
        sqlx::query("UPDATE tokens SET pool = ? WHERE id = ?")
            .bind(i64::from(pool))
            .bind(id)
            .execute(&mut *tx)
            .await?;
        let row = sqlx::query(&format!("{} WHERE t.id = ?", token_select()))
            .bind(id)
            .fetch_one(&mut *tx)
            .await?;
        let info = token_from_row(&row)?;
        tx.commit().await?;
        self.bump_auth_epoch();
        Ok(info)
    }

    /// Records that the token was used now (the caller throttles: at most once a minute).
    pub async fn touch_token(&self, token_id: i64) -> Result<(), StoreError> {
        let mut tx = self.begin_write().await?;
        sqlx::query("UPDATE tokens SET last_used_at = ? WHERE id = ?")
            .bind(now_ms())
            .bind(token_id)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(())
    }

    /// Disables (true) or enables (false) a user by name: their listing after the change;
    /// NotFound if no user has that name. Disabling twice keeps the first time.
    pub async fn set_user_disabled(
        &self,
        name: &str,
        disabled: bool,
    ) -> Result<UserInfo, StoreError> {
        let mut tx = self.begin_write().await?;
        let sql = if disabled {
            format!(
                "UPDATE users SET disabled_at = COALESCE(disabled_at, {NOW_SQL}) WHERE name = ?"
            )
        } else {
            // Enabling also lifts a catch (crate::trust): the admin has looked at the case.
            "UPDATE users SET disabled_at = NULL, caught_at = NULL WHERE name = ?".to_owned()
        };
        sqlx::query(&sql).bind(name).execute(&mut *tx).await?;
        let row = sqlx::query(
            "SELECT id, name, admin, created_at, disabled_at, caught_at FROM users WHERE name = ?",
        )
        .bind(name)
        .fetch_optional(&mut *tx)
        .await?
        .ok_or(StoreError::NotFound)?;
        let info = user_info_from_row(&row)?;
        tx.commit().await?;
        self.bump_auth_epoch();
        Ok(info)
    }

    /// A user by name.
    pub async fn user_by_name(&self, name: &str) -> Result<Option<User>, StoreError> {
        let row = sqlx::query("SELECT id, name, admin FROM users WHERE name = ?")
            .bind(name)
            .fetch_optional(self.read_pool())
            .await?;
        Ok(row.as_ref().map(user_from_row).transpose()?)
    }

    /// A user by id.
    pub async fn user(&self, id: i64) -> Result<Option<User>, StoreError> {
        let row = sqlx::query("SELECT id, name, admin FROM users WHERE id = ?")
            .bind(id)
            .fetch_optional(self.read_pool())
            .await?;
        Ok(row.as_ref().map(user_from_row).transpose()?)
    }

    /// Every user, by id.
    pub async fn users(&self) -> Result<Vec<User>, StoreError> {
        Ok(self
            .user_infos()
            .await?
            .into_iter()
            .map(|u| u.user)
            .collect())
    }

    /// Every user with their creation and disabling times, by id.
    pub async fn user_infos(&self) -> Result<Vec<UserInfo>, StoreError> {
        let rows = sqlx::query(
            "SELECT id, name, admin, created_at, disabled_at, caught_at FROM users ORDER BY id",
        )
        .fetch_all(self.read_pool())
        .await?;
        Ok(rows
            .iter()
            .map(user_info_from_row)
            .collect::<Result<Vec<_>, _>>()?)
    }
}
