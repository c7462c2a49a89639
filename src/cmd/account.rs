//! `rotorsweep user ...`, `rotorsweep token ...`, `rotorsweep audit` and `rotorsweep backup`:
//! the lab's accounts and its database, run on the server's machine against its file (safe
//! while the server runs: SQLite's locking and the busy timeout serialise the writes).
//!
//! Changes made here are recorded in the audit log under `cli:<login>` (the operating-system
//! user who ran the command), as there is no API user behind them.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Args, Subcommand};
use rotorsweep_store::{
    valid_name, AuditAction, AuditFilter, Store, StoreError, TokenRole, MAX_NAME_CHARS,
};

use super::serve::runtime;
use super::CliError;

/// The database flag every command here shares.
#[derive(Args, Debug)]
pub struct DbArg {
    /// The SQLite database.
    #[arg(long, env = "ROTORSWEEP_DB", default_value = "rotorsweep.db")]
    db: PathBuf,
}

/// `rotorsweep user ...`.
#[derive(Subcommand, Debug)]
pub enum UserCommand {
    /// Create a user and print its API token (the last line of stdout; only its hash is kept).
    Add(UserAddArgs),
    /// List the users: id, name, role, created, disabled.
    List(DbArg),
    /// Disable a user: no token of theirs authenticates any more (their jobs stay).
    Disable(UserNameArgs),
    /// Enable a disabled user again (their tokens work again unless revoked or expired).
    Enable(UserNameArgs),
}

/// Flags of `rotorsweep user add`.
#[derive(Args, Debug)]
pub struct UserAddArgs {
    /// The user's unique name.
    name: String,
    /// The SQLite database (created and migrated if new).
    #[arg(long, env = "ROTORSWEEP_DB", default_value = "rotorsweep.db")]
    db: PathBuf,
    /// May change every job, not only its own, and manage users.
    #[arg(long)]
    admin: bool,
}

/// A user name and the database.
#[derive(Args, Debug)]
pub struct UserNameArgs {
    /// The user's name.
    name: String,
    #[command(flatten)]
    db: DbArg,
}

/// `rotorsweep token ...`.
#[derive(Subcommand, Debug)]
pub enum TokenCommand {
    /// Create a token for a user and print it (the last line of stdout; only its hash is kept).
    Create(TokenCreateArgs),
    /// List tokens (of one user, or everyone's): id, user, name, role, state, times.
    List(TokenListArgs),
    /// Revoke a token by its id (from `token list`); it answers 401 from then on.
    Revoke(TokenRevokeArgs),
}

/// Flags of `rotorsweep token create`.
#[derive(Args, Debug)]
pub struct TokenCreateArgs {
    /// Whose token.
    #[arg(long)]
    user: String,
    /// A name for it, unique per user (default token-ID).
    #[arg(long)]
    name: Option<String>,
    /// A worker token: only the lease routes (for `rotorsweep worker`, Slurm, Kubernetes). It
    /// leases only its own user's jobs, unless `--pool`.
    #[arg(long)]
    worker: bool,
    /// A pool worker token (implies `--worker`): leases the points of every user's jobs, its
    /// results for others spot-checked at `serve --verify-fraction`. The lab's decision: only
    /// whoever runs this command on the server's database grants it.
    #[arg(long)]
    pool: bool,
    /// Expires after this long: a number with s, m, h or d (`30d`, `12h`); default never.
    #[arg(long, value_parser = parse_duration)]
    expires_in: Option<u64>,
    #[command(flatten)]
    db: DbArg,
}

/// Flags of `rotorsweep token list`.
#[derive(Args, Debug)]
pub struct TokenListArgs {
    /// Only this user's tokens.
    #[arg(long)]
    user: Option<String>,
    #[command(flatten)]
    db: DbArg,
}

/// Flags of `rotorsweep token revoke`.
#[derive(Args, Debug)]
pub struct TokenRevokeArgs {
    /// The token's id.
    id: i64,
    #[command(flatten)]
    db: DbArg,
}

/// Flags of `rotorsweep audit`.
#[derive(Args, Debug)]
pub struct AuditArgs {
    /// Only this actor's entries (a user name, `server`, or `cli:<login>`).
    #[arg(long)]
    actor: Option<String>,
    /// Only this action (submit, pause, resume, cancel, retry, delete, token_create,
    /// token_revoke, user_add, user_disable, user_enable, verification_failed).
    #[arg(long, value_parser = parse_action)]
    action: Option<AuditAction>,
    /// Only entries about this target (`job 12`, `token 3`, `user bob`).
    #[arg(long)]
    target: Option<String>,
    /// At most this many, newest first.
    #[arg(long, default_value_t = 100)]
    limit: u64,
    #[command(flatten)]
    db: DbArg,
}

/// Flags of `rotorsweep backup`.
#[derive(Args, Debug)]
pub struct BackupArgs {
    /// The SQLite file (it may be in use by a running server).
    #[arg(long, env = "ROTORSWEEP_DB", default_value = "rotorsweep.db")]
    db: PathBuf,
    /// The new file to write (must not exist).
    #[arg(long)]
    to: PathBuf,
}

/// `30d`, `12h`, `90m`, `3600s` or `3600` as seconds.
fn parse_duration(s: &str) -> Result<u64, String> {
    let s = s.trim();
    let (digits, unit) = match s.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => (&s[..i], c),
        _ => (s, 's'),
    };
    let n: u64 = digits
        .parse()
        .map_err(|_| format!("{s:?} is not a duration like 30d, 12h, 90m or 3600s"))?;
    let scale = match unit {
        's' => 1,
        'm' => 60,
        'h' => 3600,
        'd' => 86_400,
        _ => return Err(format!("{s:?}: the unit must be s, m, h or d")),
    };
    match n.checked_mul(scale) {
        Some(v) if v > 0 => Ok(v),
        _ => Err(format!("{s:?} must be a positive duration")),
    }
}

fn parse_action(s: &str) -> Result<AuditAction, String> {
    AuditAction::parse(s).ok_or_else(|| {
        let all: Vec<&str> = AuditAction::ALL.iter().map(|a| a.as_str()).collect();
        format!("unknown action {s:?}; one of {}", all.join(", "))
    })
}

/// The audit actor of this command.
fn cli_actor() -> String {
    let login = std::env::var("USER")
        .or_else(|_| std::env::var("LOGNAME"))
        .unwrap_or_else(|_| "unknown".into());
    format!("cli:{login}")
}

fn check_name(what: &str, name: &str) -> Result<(), CliError> {
    if valid_name(name) {
        Ok(())
    } else {
        Err(CliError::Input(format!(
            "the {what} name must be 1 to {MAX_NAME_CHARS} letters, digits, '.', '_' or '-', not {name:?}"
        )))
    }
}

/// Opens an existing database (a missing file is an input error, not a new empty database).
async fn open_existing(db: &Path) -> Result<Store, CliError> {
    if !db.exists() {
        return Err(CliError::Input(format!("no database at {}", db.display())));
    }
    Ok(Store::open(db)
        .await
        .with_context(|| format!("cannot open {}", db.display()))?)
}

fn runtime_err(e: StoreError, what: &str) -> CliError {
    match e {
        StoreError::Conflict(m) => CliError::Input(m),
        e => CliError::Runtime(anyhow::Error::new(e).context(what.to_owned())),
    }
}

async fn audit(store: &Store, action: AuditAction, target: &str, detail: &str) {
    if let Err(e) = store
        .record_audit_as(None, &cli_actor(), action, target, detail)
        .await
    {
        eprintln!("rotorsweep: warning: the audit entry was not recorded: {e}");
    }
}

fn dash(v: &Option<String>) -> &str {
    v.as_deref().unwrap_or("-")
}

/// Runs `rotorsweep user ...`.
pub fn user(cmd: UserCommand) -> Result<(), CliError> {
    runtime()?.block_on(async {
        match cmd {
            UserCommand::Add(args) => {
                check_name("user", &args.name)?;
                let store = Store::open(&args.db)
                    .await
                    .with_context(|| format!("cannot open {}", args.db.display()))?;
                let (user, token) = store
                    .add_user(&args.name, args.admin)
                    .await
                    .map_err(|e| runtime_err(e, "cannot add the user"))?;
                let role = if user.admin { "admin" } else { "member" };
                audit(
                    &store,
                    AuditAction::UserAdd,
                    &format!("user {}", user.name),
                    role,
                )
                .await;
                println!(
                    "created user {} (id {}{})",
                    user.name,
                    user.id,
                    if user.admin { ", admin" } else { "" }
                );
                println!("{token}");
            }
            UserCommand::List(db) => {
                let store = open_existing(&db.db).await?;
                let users = store
                    .user_infos()
                    .await
                    .map_err(|e| runtime_err(e, "cannot list the users"))?;
                println!(
                    "{:>4}  {:<20} {:<7} {:<25} disabled",
                    "id", "name", "role", "created"
                );
                for u in users {
                    let role = if u.user.admin { "admin" } else { "member" };
                    println!(
                        "{:>4}  {:<20} {:<7} {:<25} {}",
                        u.user.id,
                        u.user.name,
                        role,
                        u.created_at,
                        dash(&u.disabled_at)
                    );
                }
            }
            UserCommand::Disable(args) => set_disabled(args, true).await?,
            UserCommand::Enable(args) => set_disabled(args, false).await?,
        }
        Ok(())
    })
}

async fn set_disabled(args: UserNameArgs, disabled: bool) -> Result<(), CliError> {
    let store = open_existing(&args.db.db).await?;
    store
        .set_user_disabled(&args.name, disabled)
        .await
        .map_err(|e| match e {
            StoreError::NotFound => CliError::Input(format!("no user named {:?}", args.name)),
            e => runtime_err(e, "cannot change the user"),
        })?;
    let (action, word) = if disabled {
        (AuditAction::UserDisable, "disabled")
    } else {
        (AuditAction::UserEnable, "enabled")
    };
    audit(&store, action, &format!("user {}", args.name), "").await;
    println!("{word} user {}", args.name);
    Ok(())
}

/// Runs `rotorsweep token ...`.
pub fn token(cmd: TokenCommand) -> Result<(), CliError> {
    runtime()?.block_on(async {
        match cmd {
            TokenCommand::Create(args) => {
                if let Some(name) = &args.name {
                    check_name("token", name)?;
                }
                let store = open_existing(&args.db.db).await?;
                let user = store
                    .user_by_name(&args.user)
                    .await
                    .map_err(|e| runtime_err(e, "cannot read the user"))?
                    .ok_or_else(|| CliError::Input(format!("no user named {:?}", args.user)))?;
                let role = if args.worker || args.pool {
                    TokenRole::Worker
                } else {
                    TokenRole::User
                };
                let expires = args.expires_in.map(|s| {
                    let now = std::time::SystemTime::now()
                        .duration_since(std::time::UNIX_EPOCH)
                        .unwrap_or_default()
                        .as_millis() as i64;
                    now.saturating_add((s as i64).saturating_mul(1000))
                });
                let (mut info, token) = store
                    .create_token(user.id, args.name.as_deref(), role, expires)
                    .await
                    .map_err(|e| runtime_err(e, "cannot create the token"))?;
                if args.pool {
                    info = store
                        .set_token_pool(info.id, true)
                        .await
                        .map_err(|e| runtime_err(e, "cannot make the token a pool token"))?;
                    audit(
                        &store,
                        AuditAction::TokenPool,
                        &format!("token {}", info.id),
                        &format!("{} for {}: pool", info.name, info.user),
                    )
                    .await;
                }
                audit(
                    &store,
                    AuditAction::TokenCreate,
                    &format!("token {}", info.id),
                    &format!("{} for {}, role {}", info.name, info.user, role.as_str()),
                )
                .await;
                println!(
                    "created token {} ({}, role {}{}, for {}{})",
                    info.id,
                    info.name,
                    role.as_str(),
                    if info.pool { ", pool" } else { "" },
                    info.user,
                    info.expires_at
                        .as_deref()
                        .map(|t| format!(", expires {t}"))
                        .unwrap_or_default()
                );
                println!("{token}");
            }
            TokenCommand::List(args) => {
                let store = open_existing(&args.db.db).await?;
                let user_id = match &args.user {
                    None => None,
                    Some(name) => Some(
                        store
                            .user_by_name(name)
                            .await
                            .map_err(|e| runtime_err(e, "cannot read the user"))?
                            .ok_or_else(|| CliError::Input(format!("no user named {name:?}")))?
                            .id,
                    ),
                };
                let tokens = store
                    .tokens(user_id)
                    .await
                    .map_err(|e| runtime_err(e, "cannot list the tokens"))?;
                println!(
                    "{:>4}  {:<16} {:<20} {:<6} {:<8} {:<25} {:<25} last used",
                    "id", "user", "name", "role", "state", "created", "expires"
                );
                for t in tokens {
                    let state = t.state();
                    println!(
                        "{:>4}  {:<16} {:<20} {:<6} {:<8} {:<25} {:<25} {}",
                        t.id,
                        t.user,
                        t.name,
                        t.role.as_str(),
                        state,
                        t.created_at,
                        dash(&t.expires_at),
                        dash(&t.last_used_at)
                    );
                }
            }
            TokenCommand::Revoke(args) => {
                let store = open_existing(&args.db.db).await?;
                let info = store.revoke_token_id(args.id).await.map_err(|e| match e {
                    StoreError::NotFound => {
                        CliError::Input(format!("no token with id {}", args.id))
                    }
                    e => runtime_err(e, "cannot revoke the token"),
                })?;
                audit(
                    &store,
                    AuditAction::TokenRevoke,
                    &format!("token {}", info.id),
                    &format!("{} of {}", info.name, info.user),
                )
                .await;
                println!("revoked token {} ({} of {})", info.id, info.name, info.user);
            }
        }
        Ok(())
    })
}

/// Runs `rotorsweep audit`: one line per entry, newest first.
pub fn audit_log(args: AuditArgs) -> Result<(), CliError> {
    runtime()?.block_on(async {
        let store = open_existing(&args.db.db).await?;
        let entries = store
            .audit(&AuditFilter {
                actor: args.actor,
                action: args.action,
                target: args.target,
                limit: Some(args.limit),
                ..AuditFilter::default()
            })
            .await
            .map_err(|e| runtime_err(e, "cannot read the audit log"))?;
        for e in entries {
            println!(
                "{}  {:>6}  {:<16} {:<20} {:<14} {}",
                e.at,
                e.id,
                e.actor,
                e.action.as_str(),
                e.target,
                e.detail
            );
        }
        Ok(())
    })
}

/// Runs `rotorsweep backup`: a consistent copy while a server may be writing.
pub fn backup(args: BackupArgs) -> Result<(), CliError> {
    if args.to.exists() {
        return Err(CliError::Input(format!(
            "{} exists; a backup never overwrites a file",
            args.to.display()
        )));
    }
    runtime()?.block_on(async {
        let store = open_existing(&args.db).await?;
        store
            .backup_to(&args.to)
            .await
            .map_err(|e| runtime_err(e, "the backup failed"))?;
        store.close().await;
        println!("backed up {} to {}", args.db.display(), args.to.display());
        Ok(())
    })
}
