//! `rotorsweep sweep`: a job spec run locally, no server.
//!
//! Points are computed in blocks (the kernel spreads a block over the threads and keeps its SIMD
//! lanes full, refilling the lanes of points that diverge) and written out in index order as
//! each block finishes, so memory stays flat for large sweeps and the progress bar moves.
//! Continuation chains and refinement rounds go through `rotorsweep_explore::local`, which
//! computes chains in parallel (each in order) and refines until every bracket is within the
//! tolerance. The output file is written under a temporary name and renamed at the end: a failed
//! or interrupted run leaves no partial file behind.

use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rotorsweep_explore::{local, summary_for, DynSummary};
use rotorsweep_kernel::{compute_points_parallel, PointParams, PointResult};
use rotorsweep_parquet::Table;
use rotorsweep_spec::{output, presets, JobSpec};

use super::{fmt_num, CliError};

/// Points computed before their results are written out: large enough that the threads' last
/// partly filled round of SIMD lanes costs little, small enough for a progress bar.
const BLOCK: usize = 1024;

/// Flags of `rotorsweep sweep`.
#[derive(Args, Debug)]
#[command(group(clap::ArgGroup::new("input").required(true).args(["spec", "preset"])))]
pub struct SweepArgs {
    /// The job spec file (JSON, docs/api.md's job spec).
    #[arg(long)]
    spec: Option<PathBuf>,
    /// A preset of the paper's figures instead of a spec file (e.g. fig1).
    #[arg(long)]
    preset: Option<String>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Write the points to this file: `.json` gives {"points": [...]}, `.csv` a table,
    /// `.parquet` the same table as Parquet; `.samples.csv` and `.samples.parquet` the long
    /// table of Poincare samples (docs/export.md).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write the job's summary as JSON, exactly as the server's analysis route answers:
    /// basin fractions (a `basins` job), branches (a continuation "both"), boundaries (any
    /// other one-axis job), attractors (a two-axis job, e.g. a basin map over X0 and Y0).
    #[arg(long)]
    summary: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Format {
    Json,
    Csv,
    /// The long table, one row per Poincare sample (the server's samples.csv).
    SamplesCsv,
    Parquet(Table),
}

/// Reads and validates the spec named by the flags.
fn load_spec(args: &SweepArgs) -> Result<JobSpec, CliError> {
    if let Some(name) = &args.preset {
        if presets::preset(name).is_none() {
            return Err(CliError::Input(format!(
                "unknown preset {name:?}; the presets are: {}",
                presets::PRESET_NAMES.join(", ")
            )));
        }
        let json = serde_json::json!({ "preset": name }).to_string();
        return Ok(JobSpec::parse_new(&json)?);
    }
    let path = args
        .spec
        .as_ref()
        .expect("clap requires --spec or --preset");
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Input(format!("cannot read spec {}: {e}", path.display())))?;
    // A new job, as the server creates it: an analysis spec converges unless it says not to.
    JobSpec::parse_new(&text).map_err(|e| CliError::Input(format!("{}: {e}", path.display())))
}

fn out_format(path: &Path) -> Result<Format, CliError> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let samples = name.ends_with(".samples.csv") || name.ends_with(".samples.parquet");
    match (path.extension().and_then(|e| e.to_str()), samples) {
        (Some("json"), _) => Ok(Format::Json),
        (Some("csv"), false) => Ok(Format::Csv),
        (Some("csv"), true) => Ok(Format::SamplesCsv),
        (Some("parquet"), false) => Ok(Format::Parquet(Table::Points)),
        (Some("parquet"), true) => Ok(Format::Parquet(Table::Samples)),
        _ => Err(CliError::Input(format!(
            "--out {}: the file name must end in .json, .csv or .parquet",
            path.display()
        ))),
    }
}

/// Where results go: a temporary file renamed into place at the end, or stdout as a table.
struct Sink {
    format: Option<Format>,
    out: Box<dyn Write>,
    /// The Parquet file being written (`out` is then unused).
    parquet: Option<rotorsweep_parquet::Writer<BufWriter<File>>>,
    temp: Option<(PathBuf, PathBuf)>,
    first: bool,
}

impl Sink {
    fn new(path: Option<&Path>, spec: &JobSpec) -> Result<Sink, CliError> {
        let Some(path) = path else {
            return Ok(Sink {
                format: None,
                out: Box::new(BufWriter::new(std::io::stdout().lock())),
                parquet: None,
                temp: None,
                first: true,
            });
        };
        let format = out_format(path)?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !dir.is_dir() {
            return Err(CliError::Input(format!(
                "--out {}: directory {} does not exist",
                path.display(),
                dir.display()
            )));
        }
        let name = path
            .file_name()
            .ok_or_else(|| CliError::Input(format!("--out {}: not a file name", path.display())))?;
        let temp = dir.join(format!(
            ".{}.partial-{}",
            name.to_string_lossy(),
            std::process::id()
        ));
        let file = File::create(&temp)
            .map_err(|e| CliError::Input(format!("cannot write {}: {e}", temp.display())))?;
        let mut out: Box<dyn Write> = Box::new(std::io::sink());
        let mut parquet = None;
        match format {
            Format::Parquet(table) => {
                let options = rotorsweep_parquet::Options::default();
                let w = rotorsweep_parquet::Writer::new(BufWriter::new(file), table, spec, options)
                    .map_err(|e| CliError::Runtime(e.into()))?;
                parquet = Some(w);
            }
            _ => out = Box::new(BufWriter::new(file)),
        }
        match format {
            Format::Json => out.write_all(b"{\"points\": [")?,
            Format::Csv => writeln!(out, "{}", output::csv_header_for(spec))?,
            Format::SamplesCsv => writeln!(out, "{}", output::tidy_header())?,
            Format::Parquet(_) => {}
        }
        Ok(Sink {
            format: Some(format),
            out,
            parquet,
            temp: Some((temp, path.to_path_buf())),
            first: true,
        })
    }

    /// Writes one point; `tag` is its branch or basin sample (empty for other jobs, whose
    /// output stays what it always was).
    fn write(
        &mut self,
        index: usize,
        p: &PointParams,
        r: &PointResult,
        tag: output::PointTag,
    ) -> anyhow::Result<()> {
        match self.format {
            Some(Format::Json) => {
                if !self.first {
                    self.out.write_all(b",\n")?;
                }
                serde_json::to_writer(&mut self.out, &output::point_json_tagged(index, p, r, tag))?;
            }
            Some(Format::Csv) => writeln!(
                self.out,
                "{}",
                output::csv_row_tagged(index, p, Some(r), tag)
            )?,
            Some(Format::SamplesCsv) => {
                let mut rows = String::new();
                output::tidy_rows(&mut rows, index, p, r);
                self.out.write_all(rows.as_bytes())?;
            }
            Some(Format::Parquet(_)) => {
                if let Some(w) = self.parquet.as_mut() {
                    w.push(&rotorsweep_parquet::Point {
                        index: index as u64,
                        params: p,
                        result: Some(r),
                        tag,
                        computed_by: None,
                    })?;
                }
            }
            None => {
                if self.first {
                    writeln!(
                        self.out,
                        "{:>7} {:>10} {:>10} {:>10} {:>10} {:>8} {:>16} {:>10} {:>10}",
                        "index", "s", "alpha", "beta", "zeta", "f", "regime", "LLE", "max R"
                    )?;
                }
                let m = &p.model;
                writeln!(
                    self.out,
                    "{index:>7} {:>10} {:>10} {:>10} {:>10} {:>8} {:>16} {:>10} {:>10}",
                    m.s,
                    m.alpha,
                    m.beta,
                    format!("{:.6}", m.zeta),
                    m.f,
                    r.regime.kind.label(),
                    r.lle.map_or("-".to_string(), fmt_num),
                    fmt_num(r.max_r)
                )?;
            }
        }
        self.first = false;
        Ok(())
    }

    fn finish(mut self) -> anyhow::Result<()> {
        if self.format == Some(Format::Json) {
            self.out.write_all(b"]}\n")?;
        }
        self.out.flush()?;
        if let Some(w) = self.parquet.take() {
            // The footer, then the file's buffer; closed when `w`'s file drops here.
            w.finish()?.flush()?;
        }
        // Close the file before it is renamed.
        self.out = Box::new(std::io::sink());
        if let Some((temp, path)) = self.temp.take() {
            std::fs::rename(&temp, &path)
                .with_context(|| format!("cannot move output into {}", path.display()))?;
        }
        Ok(())
    }
}

impl Drop for Sink {
    fn drop(&mut self) {
        // Only reached with `temp` still set when the sweep failed: remove the partial file.
        if let Some((temp, _)) = self.temp.take() {
            let _ = std::fs::remove_file(temp);
        }
    }
}

/// Runs `rotorsweep sweep`.
pub fn run(args: SweepArgs) -> Result<(), CliError> {
    let spec = load_spec(&args)?;
    if args.threads == Some(0) {
        return Err(CliError::Input("--threads must be at least 1".into()));
    }
    let mut summary = summary_start(&spec, args.summary.as_deref())?;
    let mut sink = Sink::new(args.out.as_deref(), &spec)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .context("cannot start the worker threads")?;
    let total = spec.point_count();
    let bar = if std::io::stderr().is_terminal() {
        let b = ProgressBar::new(total as u64);
        b.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} points ({per_sec}, eta {eta})",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    if spec.continuation().is_some() || spec.refine().is_some() {
        // Chains (each point starts from its neighbour's final state) and refinement rounds
        // (points added where the regime changes) are not blocks of independent points: the
        // local runner computes them whole, the same way the server's workers do.
        let results = pool
            .install(|| local::run_with_progress(&spec, |n| bar.set_position(n as u64)))
            .map_err(|e| CliError::Input(format!("continuation state: {e}")))?;
        bar.set_length(results.len() as u64);
        for (index, r) in &results {
            let i = *index as usize;
            sink.write(i, &spec.point(i), r, spec.point_tag(*index))?;
            if let Some(s) = summary.as_mut() {
                s.add(*index, Some(r))
                    .map_err(|e| anyhow::anyhow!("--summary: {e}"))?;
            }
        }
    } else {
        let mut start = 0;
        while start < total {
            let end = (start + BLOCK).min(total);
            let params: Vec<PointParams> = (start..end).map(|i| spec.point(i)).collect();
            let results: Vec<PointResult> = pool.install(|| compute_points_parallel(&params));
            bar.inc(params.len() as u64);
            for (offset, (p, r)) in params.iter().zip(&results).enumerate() {
                let i = start + offset;
                sink.write(i, p, r, spec.point_tag(i as u64))?;
                if let Some(s) = summary.as_mut() {
                    s.add(i as u64, Some(r))
                        .map_err(|e| anyhow::anyhow!("--summary: {e}"))?;
                }
            }
            start = end;
        }
    }
    bar.finish_and_clear();
    sink.finish()?;
    summary_finish(summary, args.summary.as_deref())?;
    Ok(())
}

/// The summary `--summary` asks for (fed every point in index order), checked before any
/// point is computed.
fn summary_start(
    spec: &JobSpec,
    path: Option<&Path>,
) -> Result<Option<Box<dyn DynSummary>>, CliError> {
    let Some(path) = path else { return Ok(None) };
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    if dir.is_some_and(|d| !d.is_dir()) {
        return Err(CliError::Input(format!(
            "--summary {}: its directory does not exist",
            path.display()
        )));
    }
    summary_for(spec)
        .map(Some)
        .map_err(|e| CliError::Input(format!("--summary: {e}")))
}

/// Writes the summary's JSON (the server's route's answer) to `path`, through a temporary
/// file, so that a failed write leaves no partial file.
fn summary_finish(summary: Option<Box<dyn DynSummary>>, path: Option<&Path>) -> anyhow::Result<()> {
    let (Some(summary), Some(path)) = (summary, path) else {
        return Ok(());
    };
    let answer = summary
        .finish_boxed()
        .map_err(|e| anyhow::anyhow!("--summary: {e}"))?;
    let bytes = serde_json::to_vec(&answer)?;
    let temp = path.with_extension(format!("partial-{}", std::process::id()));
    std::fs::write(&temp, bytes).with_context(|| format!("cannot write {}", temp.display()))?;
    std::fs::rename(&temp, path).with_context(|| format!("cannot move into {}", path.display()))?;
    Ok(())
}
