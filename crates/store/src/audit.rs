//! The audit log: who did what, in the order it happened. Entries are only ever appended;
//! an admin reads them over `GET /api/v1/audit` or with `rotorsweep audit`.

use sqlx::Row;

use crate::db::NOW_SQL;
use crate::{Store, StoreError, User};

/// What an audit entry records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum AuditAction {
    /// A job was submitted.
    Submit,
    /// A job was paused.
    Pause,
    /// A job was resumed.
    Resume,
    /// A job was cancelled.
    Cancel,
    /// A job's failed points were re-queued.
    Retry,
    /// A job was deleted.
    Delete,
    /// A token was created.
    TokenCreate,
    /// A token was revoked.
    TokenRevoke,
    /// A user was created.
    UserAdd,
    /// A user was disabled.
    UserDisable,
    /// A user was enabled again.
    UserEnable,
    /// A remote worker's reported result did not match the server's recomputation.
    VerificationFailed,
    /// A remote worker reported more errors than its lease's budget (the rest given back).
    ErrorsRefused,
    /// An admin made a worker token a pool token, or an ordinary one again.
    TokenPool,
}

impl AuditAction {
    /// Every action, for listings and parsing.
    pub const ALL: [AuditAction; 14] = [
        AuditAction::Submit,
        AuditAction::Pause,
        AuditAction::Resume,
        AuditAction::Cancel,
        AuditAction::Retry,
        AuditAction::Delete,
        AuditAction::TokenCreate,
        AuditAction::TokenRevoke,
        AuditAction::UserAdd,
        AuditAction::UserDisable,
        AuditAction::UserEnable,
        AuditAction::VerificationFailed,
        AuditAction::ErrorsRefused,
        AuditAction::TokenPool,
    ];

    /// The stored and API form: "submit", "token_create", "verification_failed", ...
    pub fn as_str(&self) -> &'static str {
        match self {
            AuditAction::Submit => "submit",
            AuditAction::Pause => "pause",
            AuditAction::Resume => "resume",
            AuditAction::Cancel => "cancel",
            AuditAction::Retry => "retry",
            AuditAction::Delete => "delete",
            AuditAction::TokenCreate => "token_create",
            AuditAction::TokenRevoke => "token_revoke",
            AuditAction::UserAdd => "user_add",
            AuditAction::UserDisable => "user_disable",
            AuditAction::UserEnable => "user_enable",
            AuditAction::VerificationFailed => "verification_failed",
            AuditAction::ErrorsRefused => "errors_refused",
            AuditAction::TokenPool => "token_pool",
        }
    }

    /// Parses [`AuditAction::as_str`]'s form.
    pub fn parse(s: &str) -> Option<AuditAction> {
        AuditAction::ALL.into_iter().find(|a| a.as_str() == s)
    }
}

/// One audit entry.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AuditEntry {
    /// Ascending with time.
    pub id: i64,
    /// RFC 3339 UTC.
    pub at: String,
    /// The user's name at the time, or [`SERVER_ACTOR`].
    pub actor: String,
    /// What was done.
    pub action: AuditAction,
    /// To what: "job 12", "token 3", "user bob".
    pub target: String,
    /// Free text.
    pub detail: String,
}

/// Listing filter of the audit log (all optional; newest first).
#[derive(Clone, Debug, Default)]
pub struct AuditFilter {
    /// Only this actor's entries.
    pub actor: Option<String>,
    /// Only this action.
    pub action: Option<AuditAction>,
    /// Only entries about this target ("job 12").
    pub target: Option<String>,
    /// Only entries at or after this RFC 3339 UTC time (compared as text).
    pub since: Option<String>,
    /// Only entries older than this id (stable paging while entries are added).
    pub before_id: Option<i64>,
    /// At most this many (default 100).
    pub limit: Option<u64>,
    /// Skip this many.
    pub offset: Option<u64>,
}

/// The actor name of entries the server itself records (a failed verification).
pub const SERVER_ACTOR: &str = "server";

impl Store {
    /// Appends an entry: `actor` did `action` to `target` ("job 12", "token 3", "user bob"),
    /// with free-text `detail`. `actor` None is the server itself (recorded as
    /// [`SERVER_ACTOR`]), e.g. for [`AuditAction::VerificationFailed`]. Returns the entry's id.
    pub async fn record_audit(
        &self,
        actor: Option<&User>,
        action: AuditAction,
        target: &str,
        detail: &str,
    ) -> Result<i64, StoreError> {
        let name = actor.map_or(SERVER_ACTOR, |u| u.name.as_str());
        self.record_audit_as(actor.map(|u| u.id), name, action, target, detail)
            .await
    }

    /// [`Store::record_audit`] under any actor name: `rotorsweep user disable` run on the
    /// server's machine records `cli:<login>`, having no user of the service behind it.
    pub async fn record_audit_as(
        &self,
        actor_id: Option<i64>,
        actor: &str,
        action: AuditAction,
        target: &str,
        detail: &str,
    ) -> Result<i64, StoreError> {
        let mut tx = self.begin_write().await?;
        let id: i64 = sqlx::query_scalar(&format!(
            "INSERT INTO audit (at, actor_id, actor, action, target, detail) \
             VALUES ({NOW_SQL}, ?, ?, ?, ?, ?) RETURNING id"
        ))
        .bind(actor_id)
        .bind(actor)
        .bind(action.as_str())
        .bind(target)
        .bind(detail)
        .fetch_one(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(id)
    }

    /// Entries matching `filter`, newest first.
    pub async fn audit(&self, filter: &AuditFilter) -> Result<Vec<AuditEntry>, StoreError> {
        let rows = sqlx::query(
            "SELECT id, at, actor, action, target, detail FROM audit \
             WHERE (?1 IS NULL OR actor = ?1) AND (?2 IS NULL OR action = ?2) \
             AND (?3 IS NULL OR target = ?3) AND (?4 IS NULL OR at >= ?4) \
             AND (?5 IS NULL OR id < ?5) \
             ORDER BY id DESC LIMIT ?6 OFFSET ?7",
        )
        .bind(filter.actor.as_deref())
        .bind(filter.action.map(|a| a.as_str()))
        .bind(filter.target.as_deref())
        .bind(filter.since.as_deref())
        .bind(filter.before_id)
        .bind(i64::try_from(filter.limit.unwrap_or(100)).unwrap_or(i64::MAX))
        .bind(i64::try_from(filter.offset.unwrap_or(0)).unwrap_or(i64::MAX))
        .fetch_all(self.read_pool())
        .await?;
        rows.iter()
            .map(|row| {
                let action: String = row.try_get("action")?;
                Ok(AuditEntry {
                    id: row.try_get("id")?,
                    at: row.try_get("at")?,
                    actor: row.try_get("actor")?,
                    action: AuditAction::parse(&action)
                        .ok_or_else(|| StoreError::Corrupt(format!("audit action {action:?}")))?,
                    target: row.try_get("target")?,
                    detail: row.try_get("detail")?,
                })
            })
            .collect()
    }
}
