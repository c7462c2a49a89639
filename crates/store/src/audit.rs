//! The audit log: who did what, in the order it happened. Entries are only ever appended;
//! an admin reads them over `GET /api/v1/audit` or with `rotorsweep audit`.

use sqlx::Row;

use crate::db::NOW_SQL;
use crate::{AuditAction, AuditEntry, AuditFilter, Store, StoreError, User};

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
