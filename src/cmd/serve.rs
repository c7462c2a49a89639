//! `rotorsweep serve` and `rotorsweep user add`: the service and its users.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use clap::{Args, Subcommand, ValueEnum};
use rotorsweep_server::{ServeConfig, TlsFiles};
use rotorsweep_spec::Limits;

use super::CliError;

/// Log output format.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines.
    Text,
    /// One JSON object per line.
    Json,
}

/// Flags of `rotorsweep serve`.
#[derive(Args, Debug)]
pub struct ServeArgs {
    /// The SQLite database (created and migrated if new).
    #[arg(long, env = "ROTORSWEEP_DB", default_value = "rotorsweep.db")]
    db: PathBuf,
    /// Address to listen on (port 0: any free port, printed on stdout).
    #[arg(long, env = "ROTORSWEEP_BIND", default_value = "127.0.0.1:8080")]
    bind: SocketAddr,
    /// In-process workers (default: one per core; 0 = none, leave the work to remote workers).
    #[arg(long)]
    workers: Option<usize>,
    /// Lease length in seconds.
    #[arg(long, default_value_t = 60, value_parser = clap::value_parser!(u64).range(1..))]
    lease_seconds: u64,
    /// The most points one job may have.
    #[arg(long, default_value_t = rotorsweep_spec::DEFAULT_MAX_POINTS)]
    max_points: usize,
    /// The most RK4 steps of one point, (discard + keep) * steps_per_period.
    #[arg(long, default_value_t = Limits::default().max_steps_per_point)]
    max_steps_per_point: u64,
    /// The most work of one point in the cost model's units (about one flop; every stage).
    #[arg(long, default_value_t = Limits::default().max_point_work)]
    max_point_work: u64,
    /// The most bytes one point may allocate while it computes.
    #[arg(long, default_value_t = Limits::default().max_point_bytes)]
    max_point_bytes: u64,
    /// The most bytes of one point's stored result.
    #[arg(long, default_value_t = Limits::default().max_result_bytes)]
    max_result_bytes: u64,
    /// The most bytes of one job's stored results.
    #[arg(long, default_value_t = Limits::default().max_job_result_bytes)]
    max_job_result_bytes: u64,
    /// The most work of one on-demand trajectory or spectrum.
    #[arg(long, default_value_t = Limits::default().max_detail_work)]
    max_detail_work: u64,
    /// The most bytes of one on-demand trajectory or spectrum.
    #[arg(long, default_value_t = Limits::default().max_detail_bytes)]
    max_detail_bytes: u64,
    /// The most rows of one trajectory answer.
    #[arg(long, default_value_t = Limits::default().max_trajectory_rows)]
    max_trajectory_rows: u64,
    /// Serve HTTPS with this PEM certificate chain (with --tls-key); else plain HTTP, for
    /// loopback or behind a TLS reverse proxy.
    #[arg(long, requires = "tls_key", env = "ROTORSWEEP_TLS_CERT")]
    tls_cert: Option<PathBuf>,
    /// The PEM private key of --tls-cert.
    #[arg(long, requires = "tls_cert", env = "ROTORSWEEP_TLS_KEY")]
    tls_key: Option<PathBuf>,
    /// Seconds a shutdown waits for open requests and batches in hand before it exits anyway.
    #[arg(long, default_value_t = 15)]
    shutdown_grace: u64,
    /// Log format (filter with RUST_LOG, e.g. RUST_LOG=rotorsweep=debug,tower_http=info).
    #[arg(long, value_enum, default_value = "text")]
    log_format: LogFormat,
}

/// `rotorsweep user ...`.
#[derive(Subcommand, Debug)]
pub enum UserCommand {
    /// Create a user and print its API token (the last line of stdout; only its hash is kept).
    Add(UserAddArgs),
}

/// Flags of `rotorsweep user add`.
#[derive(Args, Debug)]
pub struct UserAddArgs {
    /// The user's unique name.
    name: String,
    /// The SQLite database (created and migrated if new).
    #[arg(long, env = "ROTORSWEEP_DB", default_value = "rotorsweep.db")]
    db: PathBuf,
    /// May change every job, not only its own.
    #[arg(long)]
    admin: bool,
}

fn runtime() -> Result<tokio::runtime::Runtime, CliError> {
    Ok(tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")?)
}

/// Runs `rotorsweep serve` until SIGTERM or SIGINT.
pub fn serve(args: ServeArgs) -> Result<(), CliError> {
    let defaults = ServeConfig::default();
    let cfg = ServeConfig {
        db: args.db,
        bind: args.bind,
        workers: args.workers.unwrap_or(defaults.workers),
        lease_seconds: args.lease_seconds,
        limits: Limits {
            max_points: args.max_points,
            max_steps_per_point: args.max_steps_per_point,
            max_point_work: args.max_point_work,
            max_point_bytes: args.max_point_bytes,
            max_result_bytes: args.max_result_bytes,
            max_job_result_bytes: args.max_job_result_bytes,
            max_detail_work: args.max_detail_work,
            max_detail_bytes: args.max_detail_bytes,
            max_trajectory_rows: args.max_trajectory_rows,
        },
        shutdown_grace: Duration::from_secs(args.shutdown_grace),
        tls: match (args.tls_cert, args.tls_key) {
            (Some(cert), Some(key)) => Some(TlsFiles { cert, key }),
            _ => None,
        },
        log_json: matches!(args.log_format, LogFormat::Json),
    };
    let runtime = runtime()?;
    let served = runtime.block_on(rotorsweep_server::serve(cfg));
    // Whatever a request left running past the grace period is not waited for.
    runtime.shutdown_background();
    served?;
    Ok(())
}

/// Runs `rotorsweep user ...`.
pub fn user(cmd: UserCommand) -> Result<(), CliError> {
    match cmd {
        UserCommand::Add(args) => runtime()?.block_on(async {
            let store = rotorsweep_store::Store::open(&args.db)
                .await
                .with_context(|| format!("cannot open {}", args.db.display()))?;
            let (user, token) =
                store
                    .add_user(&args.name, args.admin)
                    .await
                    .map_err(|e| match e {
                        rotorsweep_store::StoreError::Conflict(m) => CliError::Input(m),
                        e => {
                            CliError::Runtime(anyhow::Error::new(e).context("cannot add the user"))
                        }
                    })?;
            println!(
                "created user {} (id {}{})",
                user.name,
                user.id,
                if user.admin { ", admin" } else { "" }
            );
            println!("{token}");
            Ok(())
        }),
    }
}
