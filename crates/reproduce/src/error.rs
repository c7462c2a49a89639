//! The reproduction's error type.

use std::path::PathBuf;

/// Why a reproduction could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReproduceError {
    /// A figure name that names no preset of the paper.
    #[error("unknown figure {0:?} (the paper's figures are fig1 .. fig29, fig12a-c, fig27a-d)")]
    UnknownFigure(String),
    /// A preset that should be a sweep has no axis, or a single-point preset has no point.
    #[error("preset {0} does not have the shape its figure needs")]
    NotASweep(String),
    /// The preset's spec did not validate.
    #[error("preset spec: {0}")]
    Spec(#[from] rotorsweep_spec::SpecError),
    /// `--server` without a token.
    #[error("reproduce --server needs an API token: --token or ROTORSWEEP_TOKEN")]
    NoToken,
    /// The server failed or answered something unexpected.
    #[error("server: {0}")]
    Server(String),
    /// The figures' embedded font could not be registered.
    #[error("{0}")]
    Font(rotorsweep_plot::PlotError),
    /// Reading or writing a file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Drawing a figure.
    #[error("drawing {path}: {source}")]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// What went wrong.
        source: rotorsweep_plot::PlotError,
    },
    /// A continuation chain refused the state it was handed (never for the chains the
    /// studies build: every point of a chain has its neighbour's numerics).
    #[error("continuation: {0}")]
    Continuation(#[from] rotorsweep_kernel::StateError),
    /// A section to carry from an earlier report is not in it.
    #[error("carry: {0}")]
    Carry(String),
    /// The thread pool could not be built.
    #[error("thread pool: {0}")]
    ThreadPool(String),
}
