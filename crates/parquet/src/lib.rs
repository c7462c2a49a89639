//! rotorsweep's columnar export: the points and the tidy samples of a job as Parquet files,
//! with the columns of points.csv and samples.csv in their proper types (docs/export.md).
//!
//! A [`Writer`] takes a job's finished points one at a time in index order ([`Writer::push`])
//! and writes a row group whenever a bounded number of them is buffered, so that a download
//! of 250,000 points, or a local sweep, keeps flat memory. [`Writer::take_bytes`] hands over
//! what has been written so far (the server streams it into the response body: Parquet's
//! footer comes last, and everything before it can go out as soon as it is written);
//! [`Writer::finish`] writes the footer.
//!
//! ```
//! use rotorsweep_parquet::{Options, Point, Table, Writer};
//! use rotorsweep_spec::JobSpec;
//!
//! let spec = JobSpec::parse(r#"{"sweep": [{"param": "s", "values": [1.0, 1.5]}]}"#)?;
//! let mut w = Writer::new(Vec::new(), Table::Points, &spec, Options::default())?;
//! for index in 0..2 {
//!     let params = spec.point(index);
//!     // A point that used up its retries: nulls and empty Poincare lists.
//!     let point = Point { index: index as u64, params: &params, result: None,
//!                         tag: spec.point_tag(index as u64), computed_by: None };
//!     w.push(&point)?;
//! }
//! let file = w.finish()?;
//! assert_eq!(&file[..4], b"PAR1");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The columns ([`Table::Points`]): `index` INT64; `status` text; `s, alpha, beta, zeta, f`
//! DOUBLE; `regime` text, `period` INT32, `lle, max_r, rub_fraction` DOUBLE, each null where
//! the point object has null; `x, y` lists of DOUBLE (a failed point's are empty); then
//! `branch` (text, a continuation job), `sample` (INT64, a basin job), and with
//! [`Options::provenance`] `computed_by_worker, computed_by_user` (text, null when unknown).
//! [`Table::Samples`]: `index` INT64; `s, alpha, beta, zeta, f` DOUBLE; `regime` text;
//! `sample` INT32; `x, xdot, y, ydot` DOUBLE, no nulls. Every float is the f64 the kernel
//! computed, bit for bit (the point object's value, which JSON carries in its shortest
//! round-trip form). Text is UTF-8 (logical type String). The file's key/value metadata holds
//! `rotorsweep.table` (points or samples), `rotorsweep.job` (the job id, when there is one),
//! `rotorsweep.spec` (the job spec's JSON) and `rotorsweep.spec_sha256` (its hash).
//!
//! Pages are Snappy-compressed; the columns of few distinct values (status, regime, the
//! parameters of a grid, names) are dictionary-encoded, the computed floats plain.
//!
//! # Layout
//!
//! - `columns`: a column's buffered values and levels, and its schema node.
//! - `table`: the [`Point`] both tables take.
//! - `points`, `samples`: the two tables' columns, and how a point fills them.
//!
//! What it must not do: read a store, know HTTP, or compute a point.
#![deny(missing_docs)]

use std::io::Write;
use std::sync::Arc;

use parquet::basic::Compression;
use parquet::errors::ParquetError;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use rotorsweep_spec::JobSpec;
use sha2::{Digest, Sha256};

mod columns;
mod points;
mod samples;
mod table;

use columns::Encoding;
use table::Columns;
pub use table::{ComputedBy, Point};

/// A points table's row group holds at most this many points ...
pub const GROUP_POINTS: usize = 4096;
/// ... and closes after the point that brings its Poincare values (X and Y together, 8 bytes
/// each) to this many (4 MiB): the memory of a download or a sweep stays flat however many
/// points the job has and however long their samples are.
pub const GROUP_VALUES: usize = 1 << 19;
/// A samples table's row group closes after the point that brings it to this many rows
/// (12 columns, about 6 MiB buffered).
pub const GROUP_ROWS: usize = 1 << 16;

/// The media type of a Parquet file (registered with IANA in 2024).
pub const CONTENT_TYPE: &str = "application/vnd.apache.parquet";

/// Which table a [`Writer`] writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Table {
    /// One row per point (points.csv's columns).
    Points,
    /// One row per Poincare sample (samples.csv's columns).
    Samples,
}

impl Table {
    /// The table's name in the file's metadata (`rotorsweep.table`).
    pub fn name(self) -> &'static str {
        match self {
            Table::Points => "points",
            Table::Samples => "samples",
        }
    }
}

/// What a file says beyond its points.
#[derive(Clone, Copy, Debug, Default)]
pub struct Options {
    /// The job's id, written to the metadata (`rotorsweep.job`); None for a local sweep.
    pub job: Option<i64>,
    /// Whether the points table has the `computed_by_worker` and `computed_by_user` columns
    /// (the server's, as its points.csv; a local sweep's points have no worker).
    pub provenance: bool,
}

/// Why a file could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The parquet crate refused (or its output failed).
    #[error("parquet: {0}")]
    Parquet(#[from] ParquetError),
    /// Writing out the bytes failed.
    #[error("writing the parquet file: {0}")]
    Io(#[from] std::io::Error),
    /// A count does not fit its column's integer type.
    #[error("{column}: {value} does not fit the column")]
    OutOfRange {
        /// The column.
        column: &'static str,
        /// The value.
        value: u64,
    },
}

/// A Parquet file of a job's points being written to `W`.
pub struct Writer<W: Write + Send> {
    file: SerializedFileWriter<W>,
    table: Box<dyn Columns>,
}

impl<W: Write + Send> Writer<W> {
    /// Starts `table` of `spec`'s points in `out` (the file's first bytes are written now).
    pub fn new(out: W, table: Table, spec: &JobSpec, options: Options) -> Result<Self, Error> {
        let mut columns: Box<dyn Columns> = match table {
            Table::Points => Box::new(points::PointColumns::new(spec, options.provenance)),
            Table::Samples => Box::new(samples::SampleColumns::new(spec)),
        };
        let spec_json = spec.to_json();
        let mut metadata = vec![KeyValue::new(
            "rotorsweep.table".to_owned(),
            table.name().to_owned(),
        )];
        if let Some(job) = options.job {
            metadata.push(KeyValue::new("rotorsweep.job".to_owned(), job.to_string()));
        }
        metadata.push(KeyValue::new(
            "rotorsweep.spec_sha256".to_owned(),
            hex::encode(Sha256::digest(spec_json.as_bytes())),
        ));
        metadata.push(KeyValue::new("rotorsweep.spec".to_owned(), spec_json));
        let mut props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_key_value_metadata(Some(metadata));
        let mut fields = Vec::new();
        for (name, column) in columns.columns() {
            fields.push(column.node(name)?);
            props = props.set_column_dictionary_enabled(
                column.path(name),
                column.encoding() == Encoding::Dictionary,
            );
        }
        let schema = Type::group_type_builder(table.name())
            .with_fields(fields)
            .build()?;
        let file = SerializedFileWriter::new(out, Arc::new(schema), Arc::new(props.build()))?;
        Ok(Writer {
            file,
            table: columns,
        })
    }

    /// Appends one point (points must come in index order, as the table's rows go); writes a
    /// row group when enough are buffered.
    pub fn push(&mut self, point: &Point<'_>) -> Result<(), Error> {
        self.table.push(point)?;
        if self.table.full() {
            self.write_group()?;
        }
        Ok(())
    }

    /// Writes the buffered rows as one row group, column after column.
    fn write_group(&mut self) -> Result<(), Error> {
        if self.table.rows() == 0 {
            return Ok(());
        }
        let mut group = self.file.next_row_group()?;
        for (name, column) in self.table.columns() {
            let mut writer = group
                .next_column()?
                .ok_or_else(|| ParquetError::General(format!("the schema has no column {name}")))?;
            column.write_into(&mut writer)?;
            writer.close()?;
        }
        group.close()?;
        self.table.emptied();
        // Push the row group out of the parquet crate's own buffer into `W`.
        self.file.flush()?;
        Ok(())
    }

    /// Writes the last row group and the footer; returns `W`.
    pub fn finish(mut self) -> Result<W, Error> {
        self.write_group()?;
        Ok(self.file.into_inner()?)
    }
}

impl Writer<Vec<u8>> {
    /// The bytes written since the last call (all of them the first time): the magic number,
    /// then each row group once it is complete. Taking them out of the buffer does not
    /// disturb the file's offsets, which the writer counts as it writes.
    pub fn take_bytes(&mut self) -> Result<Vec<u8>, Error> {
        self.file.flush()?;
        Ok(std::mem::take(self.file.inner_mut()))
    }
}
