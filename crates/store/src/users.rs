//! Users and API tokens. A token is `rs_` followed by 32 random bytes in hex; only its
//! SHA-256 (hex) is stored, so a copy of the database does not hand out working tokens.

use rand::RngCore;
use sha2::{Digest, Sha256};
use sqlx::Row;

use crate::db::NOW_SQL;
use crate::{Store, StoreError, User};

/// The prefix of every API token.
pub const TOKEN_PREFIX: &str = "rs_";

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

fn user_from_row(row: &sqlx::sqlite::SqliteRow) -> Result<User, sqlx::Error> {
    Ok(User {
        id: row.try_get("id")?,
        name: row.try_get("name")?,
        admin: row.try_get::<i64, _>("admin")? != 0,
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

impl Store {
    /// Creates a user; returns it with its new API token (only the hash is stored).
    /// A name that is taken is a [`StoreError::Conflict`].
    pub async fn add_user(&self, name: &str, admin: bool) -> Result<(User, String), StoreError> {
        let token = new_token();
        let mut tx = self.begin_write().await?;
        let id: i64 = sqlx::query_scalar(&format!(
            "INSERT INTO users (name, admin, created_at) VALUES (?, ?, {NOW_SQL}) RETURNING id"
        ))
        .bind(name)
        .bind(i64::from(admin))
        .fetch_one(&mut *tx)
        .await
        .map_err(|e| unique_to_conflict(e, &format!("user {name:?}")))?;
        sqlx::query(&format!(
            "INSERT INTO tokens (hash, user_id, created_at) VALUES (?, ?, {NOW_SQL})"
        ))
        .bind(token_hash(&token))
        .bind(id)
        .execute(&mut *tx)
        .await?;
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

    /// Issues another token for an existing user (NotFound if the user is gone).
    pub async fn add_token(&self, user_id: i64) -> Result<String, StoreError> {
        let token = new_token();
        let mut tx = self.begin_write().await?;
        let exists: Option<i64> = sqlx::query_scalar("SELECT id FROM users WHERE id = ?")
            .bind(user_id)
            .fetch_optional(&mut *tx)
            .await?;
        if exists.is_none() {
            return Err(StoreError::NotFound);
        }
        sqlx::query(&format!(
            "INSERT INTO tokens (hash, user_id, created_at) VALUES (?, ?, {NOW_SQL})"
        ))
        .bind(token_hash(&token))
        .bind(user_id)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(token)
    }

    /// Revokes a token; true if it existed.
    pub async fn revoke_token(&self, token: &str) -> Result<bool, StoreError> {
        let mut tx = self.begin_write().await?;
        let n = sqlx::query("DELETE FROM tokens WHERE hash = ?")
            .bind(token_hash(token))
            .execute(&mut *tx)
            .await?
            .rows_affected();
        tx.commit().await?;
        Ok(n > 0)
    }

    /// The user a token belongs to.
    pub async fn authenticate(&self, token: &str) -> Result<Option<User>, StoreError> {
        let row = sqlx::query(
            "SELECT u.id, u.name, u.admin FROM tokens t JOIN users u ON u.id = t.user_id \
             WHERE t.hash = ?",
        )
        .bind(token_hash(token))
        .fetch_optional(self.read_pool())
        .await?;
        Ok(row.as_ref().map(user_from_row).transpose()?)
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
        let rows = sqlx::query("SELECT id, name, admin FROM users ORDER BY id")
            .fetch_all(self.read_pool())
            .await?;
        Ok(rows
            .iter()
            .map(user_from_row)
            .collect::<Result<Vec<_>, _>>()?)
    }
}
