//! The chunk record: the outcomes of a set of points (a lease's report, a stored chunk) as one
//! columnar binary record, every field a column, so that writing and reading it is a copy of
//! bytes rather than a parse of text.
//!
//! All numbers are little-endian. A record of `n` points is
//!
//! ```text
//! header   "RSC1"  u32 n  u32 flags (0, or 1: the convergence columns follow the data)
//! columns  n x u64 index          n x u8 outcome (0 ok, 1 diverged, 2 error)
//!          n x u8 present bits (1 best period, 2 stretching, 4 regime LLE, 8 LLE, 16 end state)
//!          n x u8 regime code (names::REGIME_NAMES; 255 for an error)
//!          n x u64 diverged period   n x u32 regime period   n x u32 best period
//!          n x f64 best residual, stretching, regime LLE, LLE, max R, rub fraction (6 columns)
//!          n x u64 compute ns   n x u32 Poincare rows   n x u32 end-state bytes
//!          n x u32 error bytes
//! data     each point's Poincare rows (poincare::ROW_BYTES a row, the layout of
//!          [`crate::poincare`]), then each end state, then each error message (UTF-8)
//! flags 1  n x u8 convergence bits (1 present, 2 converged, 4 residual)
//!          n x u32 convergence periods   n x f64 convergence residual
//! ```
//!
//! The flag is set exactly when a point of the record has a convergence outcome (the kernel's
//! convergence mode), so a record of plain points is the same bytes as before the mode.
//!
//! The form is canonical: a value that is absent is written as zero, unknown bits and trailing
//! bytes are refused, so a record read back and written again is the same bytes, and its
//! SHA-256 names its content. Reading checks every length against the bytes that are there
//! before it allocates, so a hostile record costs at most its own size.

use rotorsweep_kernel::{Poincare, PointResult, Regime, Status};

use crate::names::{regime_code, regime_from_code, regime_period};
use crate::poincare::{poincare_from_bytes, write_poincare, ROW_BYTES};
use crate::RecordError;

/// The record's first four bytes.
pub const MAGIC: [u8; 4] = *b"RSC1";
/// The header's length in bytes.
pub const HEADER_BYTES: usize = 12;
/// The bytes a point takes in the columns (its variable-length data apart).
pub const POINT_COLUMN_BYTES: usize = 8 + 3 + 8 + 4 + 4 + 6 * 8 + 8 + 3 * 4;
/// The bytes a point takes in the convergence columns (a record with flag 1).
pub const CONVERGENCE_COLUMN_BYTES: usize = 1 + 4 + 8;
/// The header flag of a record with convergence columns.
pub const FLAG_CONVERGENCE: u32 = 1;

use convergence::{CONV_CONVERGED, CONV_PRESENT, CONV_RESIDUAL};

mod convergence;

const BEST_PERIOD: u8 = 1;
const STRETCHING: u8 = 2;
const REGIME_LLE: u8 = 4;
const LLE: u8 = 8;
const END_STATE: u8 = 16;
const KNOWN_BITS: u8 = BEST_PERIOD | STRETCHING | REGIME_LLE | LLE | END_STATE;

const OK: u8 = 0;
const DIVERGED: u8 = 1;
const ERROR: u8 = 2;
const NO_REGIME: u8 = 255;

/// What became of one point of a record.
// Not boxed: as the lease's `PointOutcome`, the result is the common case and its vectors own
// the bulk of the data anyway.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// A result (ok or diverged), its compute time and, for a continuation point that ended
    /// ok, the state it ended in (the kernel's `ContinuationState` bytes).
    Computed {
        /// The kernel's result.
        result: PointResult,
        /// Compute time, nanoseconds.
        compute_ns: u64,
        /// The end state of a chain point.
        end_state: Option<Vec<u8>>,
    },
    /// The computation failed with this message.
    Error(String),
}

/// One point of a record.
#[derive(Clone, Debug, PartialEq)]
pub struct ChunkPoint {
    /// The point index in its job.
    pub index: u64,
    /// Its outcome.
    pub outcome: Outcome,
}

/// Builds a record point by point; [`ChunkWriter::finish`] lays the columns out.
#[derive(Debug, Default)]
pub struct ChunkWriter {
    index: Vec<u64>,
    outcome: Vec<u8>,
    present: Vec<u8>,
    regime: Vec<u8>,
    diverged: Vec<u64>,
    period: Vec<u32>,
    best_period: Vec<u32>,
    floats: [Vec<f64>; 6],
    compute_ns: Vec<u64>,
    rows: Vec<u32>,
    end_len: Vec<u32>,
    error_len: Vec<u32>,
    poincare: Vec<u8>,
    end_states: Vec<u8>,
    errors: Vec<u8>,
    conv_bits: Vec<u8>,
    conv_periods: Vec<u32>,
    conv_residual: Vec<f64>,
}

fn small(n: usize) -> u32 {
    // Rows, periods and lengths of one point are far below 2^32 for every job the spec admits.
    u32::try_from(n).unwrap_or(u32::MAX)
}

impl ChunkWriter {
    /// An empty record.
    pub fn new() -> ChunkWriter {
        ChunkWriter::default()
    }

    /// Points so far.
    pub fn len(&self) -> usize {
        self.index.len()
    }

    /// True before the first point.
    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// Adds a computed point.
    pub fn push_computed(
        &mut self,
        index: u64,
        r: &PointResult,
        compute_ns: u64,
        end_state: Option<&[u8]>,
    ) {
        let Regime {
            kind,
            best_period,
            stretching,
            lle: regime_lle,
        } = r.regime;
        let mut present = 0;
        let mut opt = |bit: u8, v: Option<f64>| {
            present |= if v.is_some() { bit } else { 0 };
            v.unwrap_or(0.0)
        };
        let floats = [
            opt(BEST_PERIOD, best_period.map(|(_, res)| res)),
            opt(STRETCHING, stretching),
            opt(REGIME_LLE, regime_lle),
            opt(LLE, r.lle),
            r.max_r,
            r.rub_fraction,
        ];
        if end_state.is_some() {
            present |= END_STATE;
        }
        let (outcome, diverged) = match r.status {
            Status::Ok => (OK, 0),
            Status::Diverged { period } => (DIVERGED, period as u64),
        };
        self.index.push(index);
        self.outcome.push(outcome);
        self.present.push(present);
        self.regime.push(regime_code(kind));
        self.diverged.push(diverged);
        self.period.push(small(regime_period(kind).unwrap_or(0)));
        self.best_period
            .push(small(best_period.map_or(0, |(p, _)| p)));
        for (column, v) in self.floats.iter_mut().zip(floats) {
            column.push(v);
        }
        self.compute_ns.push(compute_ns);
        self.rows.push(small(r.poincare.len()));
        write_poincare(&r.poincare, &mut self.poincare);
        let end = end_state.unwrap_or_default();
        self.end_len.push(small(end.len()));
        self.end_states.extend_from_slice(end);
        self.error_len.push(0);
        match r.convergence {
            Some(c) => {
                let mut bits = CONV_PRESENT;
                if c.converged {
                    bits |= CONV_CONVERGED;
                }
                if c.residual.is_some() {
                    bits |= CONV_RESIDUAL;
                }
                self.conv_bits.push(bits);
                self.conv_periods.push(small(c.periods));
                self.conv_residual.push(c.residual.unwrap_or(0.0));
            }
            None => self.push_no_convergence(),
        }
    }

    fn push_no_convergence(&mut self) {
        self.conv_bits.push(0);
        self.conv_periods.push(0);
        self.conv_residual.push(0.0);
    }

    /// Adds a failed point.
    pub fn push_error(&mut self, index: u64, message: &str) {
        self.index.push(index);
        self.outcome.push(ERROR);
        self.present.push(0);
        self.regime.push(NO_REGIME);
        self.diverged.push(0);
        self.period.push(0);
        self.best_period.push(0);
        for column in self.floats.iter_mut() {
            column.push(0.0);
        }
        self.compute_ns.push(0);
        self.rows.push(0);
        self.end_len.push(0);
        self.error_len.push(small(message.len()));
        self.errors.extend_from_slice(message.as_bytes());
        self.push_no_convergence();
    }

    /// Adds a point of either kind.
    pub fn push(&mut self, point: &ChunkPoint) {
        match &point.outcome {
            Outcome::Computed {
                result,
                compute_ns,
                end_state,
            } => self.push_computed(point.index, result, *compute_ns, end_state.as_deref()),
            Outcome::Error(m) => self.push_error(point.index, m),
        }
    }

    /// The record's bytes.
    pub fn finish(self) -> Vec<u8> {
        let n = self.len();
        let converging = self.conv_bits.iter().any(|b| b & CONV_PRESENT != 0);
        let mut out = Vec::with_capacity(
            HEADER_BYTES
                + n * POINT_COLUMN_BYTES
                + self.poincare.len()
                + self.end_states.len()
                + self.errors.len()
                + if converging {
                    n * CONVERGENCE_COLUMN_BYTES
                } else {
                    0
                },
        );
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&small(n).to_le_bytes());
        let flags = if converging { FLAG_CONVERGENCE } else { 0 };
        out.extend_from_slice(&flags.to_le_bytes());
        let u64s =
            |out: &mut Vec<u8>, v: &[u64]| v.iter().for_each(|x| out.extend(x.to_le_bytes()));
        let u32s =
            |out: &mut Vec<u8>, v: &[u32]| v.iter().for_each(|x| out.extend(x.to_le_bytes()));
        u64s(&mut out, &self.index);
        out.extend_from_slice(&self.outcome);
        out.extend_from_slice(&self.present);
        out.extend_from_slice(&self.regime);
        u64s(&mut out, &self.diverged);
        u32s(&mut out, &self.period);
        u32s(&mut out, &self.best_period);
        for column in &self.floats {
            column.iter().for_each(|x| out.extend(x.to_le_bytes()));
        }
        u64s(&mut out, &self.compute_ns);
        u32s(&mut out, &self.rows);
        u32s(&mut out, &self.end_len);
        u32s(&mut out, &self.error_len);
        out.extend_from_slice(&self.poincare);
        out.extend_from_slice(&self.end_states);
        out.extend_from_slice(&self.errors);
        if converging {
            out.extend_from_slice(&self.conv_bits);
            u32s(&mut out, &self.conv_periods);
            self.conv_residual
                .iter()
                .for_each(|x| out.extend(x.to_le_bytes()));
        }
        out
    }
}

/// The record of `points`.
pub fn encode(points: &[ChunkPoint]) -> Vec<u8> {
    let mut w = ChunkWriter::new();
    points.iter().for_each(|p| w.push(p));
    w.finish()
}

/// A checked record, read in place: every length and code was verified by
/// [`ChunkView::parse`], so [`ChunkView::point`] only copies.
#[derive(Clone, Copy, Debug)]
pub struct ChunkView<'a> {
    n: usize,
    columns: &'a [u8],
    /// The byte offset in `data` of each point's Poincare rows, end state and error: computed
    /// on demand from the length columns (see [`ChunkView::offsets`]).
    data: &'a [u8],
    poincare_bytes: usize,
    end_bytes: usize,
    /// The convergence columns (empty for a record without flag 1).
    convergence: &'a [u8],
}

struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, len: usize, what: &str) -> Result<&'a [u8], RecordError> {
        let end = self
            .at
            .checked_add(len)
            .filter(|e| *e <= self.bytes.len())
            .ok_or_else(|| {
                RecordError::new(format!(
                    "the record ends inside its {what} ({} bytes, {len} more needed at {})",
                    self.bytes.len(),
                    self.at
                ))
            })?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
}

fn u32_at(b: &[u8], k: usize) -> u32 {
    u32::from_le_bytes(b[4 * k..4 * k + 4].try_into().expect("4 bytes"))
}

fn u64_at(b: &[u8], k: usize) -> u64 {
    u64::from_le_bytes(b[8 * k..8 * k + 8].try_into().expect("8 bytes"))
}

/// The offsets of the columns within the column block of `n` points.
#[derive(Clone, Copy)]
struct Columns {
    n: usize,
}

impl Columns {
    fn index(self) -> (usize, usize) {
        (0, 8)
    }
    fn outcome(self) -> (usize, usize) {
        (8 * self.n, 1)
    }
    fn present(self) -> (usize, usize) {
        (9 * self.n, 1)
    }
    fn regime(self) -> (usize, usize) {
        (10 * self.n, 1)
    }
    fn diverged(self) -> (usize, usize) {
        (11 * self.n, 8)
    }
    fn period(self) -> (usize, usize) {
        (19 * self.n, 4)
    }
    fn best_period(self) -> (usize, usize) {
        (23 * self.n, 4)
    }
    fn float(self, c: usize) -> (usize, usize) {
        ((27 + 8 * c) * self.n, 8)
    }
    fn compute_ns(self) -> (usize, usize) {
        (75 * self.n, 8)
    }
    fn rows(self) -> (usize, usize) {
        (83 * self.n, 4)
    }
    fn end_len(self) -> (usize, usize) {
        (87 * self.n, 4)
    }
    fn error_len(self) -> (usize, usize) {
        (91 * self.n, 4)
    }
}

impl<'a> ChunkView<'a> {
    fn column(&self, (start, width): (usize, usize)) -> &'a [u8] {
        &self.columns[start..start + width * self.n]
    }

    fn cols(&self) -> Columns {
        Columns { n: self.n }
    }

    /// Checks a whole record; `max_points` bounds its count (a report may hold no more than
    /// its lease).
    pub fn parse(bytes: &'a [u8], max_points: usize) -> Result<ChunkView<'a>, RecordError> {
        let mut c = Cursor { bytes, at: 0 };
        let header = c.take(HEADER_BYTES, "header")?;
        if header[..4] != MAGIC {
            return Err(RecordError::new(
                "not a chunk record (its magic is not RSC1)",
            ));
        }
        let n = u32_at(header, 1) as usize;
        let flags = u32_at(header, 2);
        if flags & !FLAG_CONVERGENCE != 0 {
            return Err(RecordError::new("a chunk record's flags are 0 or 1"));
        }
        if n > max_points {
            return Err(RecordError::new(format!(
                "the record holds {n} points, at most {max_points} are expected"
            )));
        }
        let columns = c.take(n * POINT_COLUMN_BYTES, "columns")?;
        let mut view = ChunkView {
            n,
            columns,
            data: &[],
            poincare_bytes: 0,
            end_bytes: 0,
            convergence: &[],
        };
        let cols = view.cols();
        let (rows, ends, errors) = (
            view.column(cols.rows()),
            view.column(cols.end_len()),
            view.column(cols.error_len()),
        );
        let sum =
            |b: &[u8], scale: u64| -> u64 { (0..n).map(|k| u64::from(u32_at(b, k)) * scale).sum() };
        let (poincare_bytes, end_bytes, error_bytes) =
            (sum(rows, ROW_BYTES as u64), sum(ends, 1), sum(errors, 1));
        let data_len = poincare_bytes + end_bytes + error_bytes;
        let data_len = usize::try_from(data_len)
            .map_err(|_| RecordError::new("the record's data lengths overflow"))?;
        view.data = c.take(data_len, "data")?;
        if flags & FLAG_CONVERGENCE != 0 {
            view.convergence = c.take(n * CONVERGENCE_COLUMN_BYTES, "convergence columns")?;
            let bits = &view.convergence[..n];
            if !bits.iter().any(|b| b & CONV_PRESENT != 0) {
                return Err(RecordError::new(
                    "a record with convergence columns has a point that converged or not",
                ));
            }
        }
        if c.at != bytes.len() {
            return Err(RecordError::new(format!(
                "{} bytes follow the record's data",
                bytes.len() - c.at
            )));
        }
        view.poincare_bytes = poincare_bytes as usize;
        view.end_bytes = end_bytes as usize;
        let mut at = view.poincare_bytes + view.end_bytes;
        for k in 0..n {
            let len = u32_at(errors, k) as usize;
            if std::str::from_utf8(&view.data[at..at + len]).is_err() {
                return Err(RecordError::at(format!("points[{k}].error"), "not UTF-8"));
            }
            at += len;
        }
        for k in 0..n {
            view.check(k).map_err(|e| RecordError {
                field: Some(match e.field {
                    Some(f) => format!("points[{k}].{f}"),
                    None => format!("points[{k}]"),
                }),
                message: e.message,
            })?;
        }
        Ok(view)
    }

    fn byte(&self, col: (usize, usize), k: usize) -> u8 {
        self.columns[col.0 + k]
    }

    fn word(&self, col: (usize, usize), k: usize) -> u32 {
        u32_at(&self.columns[col.0..], k)
    }

    fn long(&self, col: (usize, usize), k: usize) -> u64 {
        u64_at(&self.columns[col.0..], k)
    }

    fn float(&self, c: usize, k: usize) -> f64 {
        f64::from_bits(self.long(self.cols().float(c), k))
    }

    /// The canonical-form rules of one point (the module's documentation).
    fn check(&self, k: usize) -> Result<(), RecordError> {
        let cols = self.cols();
        let (outcome, present, regime) = (
            self.byte(cols.outcome(), k),
            self.byte(cols.present(), k),
            self.byte(cols.regime(), k),
        );
        let zero_if_absent = |bit: u8, c: usize, field: &str| {
            if present & bit == 0 && self.float(c, k).to_bits() != 0 {
                Err(RecordError::at(field, "an absent value is written as 0"))
            } else {
                Ok(())
            }
        };
        if present & !KNOWN_BITS != 0 {
            return Err(RecordError::at(
                "present",
                format!("unknown bits {present:#x}"),
            ));
        }
        let (period, best) = (
            self.word(cols.period(), k),
            self.word(cols.best_period(), k),
        );
        let diverged = self.long(cols.diverged(), k);
        match outcome {
            OK | DIVERGED => {
                regime_from_code(regime, (regime == 0).then_some(period as usize))?;
                if regime != 0 && period != 0 {
                    return Err(RecordError::at(
                        "regime.period",
                        "only a periodic regime has one",
                    ));
                }
                if outcome == OK && diverged != 0 {
                    return Err(RecordError::at(
                        "diverged_at_period",
                        "an ok point has none",
                    ));
                }
                if (present & BEST_PERIOD == 0) != (best == 0) {
                    return Err(RecordError::at(
                        "regime.best_period",
                        "a best period is at least 1, and given exactly with its residual",
                    ));
                }
                zero_if_absent(BEST_PERIOD, 0, "regime.period_residual")?;
                zero_if_absent(STRETCHING, 1, "regime.stretching")?;
                zero_if_absent(REGIME_LLE, 2, "regime.lle")?;
                zero_if_absent(LLE, 3, "lle")?;
                let has_end = present & END_STATE != 0;
                if !has_end && self.word(cols.end_len(), k) != 0 {
                    return Err(RecordError::at("end_state", "end-state bytes without one"));
                }
                if self.word(cols.error_len(), k) != 0 {
                    return Err(RecordError::at("error", "a computed point has no error"));
                }
                self.check_convergence(k)?;
            }
            ERROR => {
                let blank = present == 0
                    && regime == NO_REGIME
                    && period == 0
                    && best == 0
                    && diverged == 0
                    && (0..6).all(|c| self.float(c, k).to_bits() == 0)
                    && self.long(cols.compute_ns(), k) == 0
                    && self.word(cols.rows(), k) == 0
                    && self.word(cols.end_len(), k) == 0;
                if !blank
                    || self
                        .convergence_raw(k)
                        .is_some_and(|(b, p, r)| b != 0 || p != 0 || r != 0)
                {
                    return Err(RecordError::at("error", "a failed point has no result"));
                }
            }
            o => {
                return Err(RecordError::at(
                    "outcome",
                    format!("outcome code {o} is none of 0, 1, 2"),
                ))
            }
        }
        Ok(())
    }

    /// Points in the record.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True for a record of no point.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The index of point `k` of the record.
    pub fn index(&self, k: usize) -> u64 {
        self.long(self.cols().index(), k)
    }

    /// The byte ranges in the data of point `k`'s Poincare rows, end state and error.
    fn offsets(&self, k: usize) -> [(usize, usize); 3] {
        let cols = self.cols();
        let before = |col: (usize, usize), scale: usize| -> usize {
            (0..k).map(|j| self.word(col, j) as usize * scale).sum()
        };
        let p0 = before(cols.rows(), ROW_BYTES);
        let e0 = self.poincare_bytes + before(cols.end_len(), 1);
        let m0 = self.poincare_bytes + self.end_bytes + before(cols.error_len(), 1);
        [
            (p0, p0 + self.word(cols.rows(), k) as usize * ROW_BYTES),
            (e0, e0 + self.word(cols.end_len(), k) as usize),
            (m0, m0 + self.word(cols.error_len(), k) as usize),
        ]
    }

    /// Point `k` of the record (k < len).
    pub fn point(&self, k: usize) -> Result<ChunkPoint, RecordError> {
        self.point_at(k, self.offsets(k))
    }

    fn point_at(
        &self,
        k: usize,
        [p, e, m]: [(usize, usize); 3],
    ) -> Result<ChunkPoint, RecordError> {
        let cols = self.cols();
        let index = self.index(k);
        let outcome = match self.byte(cols.outcome(), k) {
            ERROR => {
                let text = std::str::from_utf8(&self.data[m.0..m.1])
                    .map_err(|_| RecordError::at(format!("points[{k}].error"), "not UTF-8"))?;
                Outcome::Error(text.to_owned())
            }
            outcome => {
                let present = self.byte(cols.present(), k);
                let opt = |bit: u8, c: usize| (present & bit != 0).then(|| self.float(c, k));
                let regime = self.byte(cols.regime(), k);
                let period = self.word(cols.period(), k) as usize;
                let kind = regime_from_code(regime, (regime == 0).then_some(period))?;
                let best = self.word(cols.best_period(), k) as usize;
                let status = match outcome {
                    OK => Status::Ok,
                    _ => Status::Diverged {
                        period: usize::try_from(self.long(cols.diverged(), k)).map_err(|_| {
                            RecordError::at(format!("points[{k}].diverged_at_period"), "too large")
                        })?,
                    },
                };
                let poincare: Poincare = poincare_from_bytes(&self.data[p.0..p.1], None)?;
                Outcome::Computed {
                    result: PointResult {
                        status,
                        poincare,
                        regime: Regime {
                            kind,
                            best_period: opt(BEST_PERIOD, 0).map(|res| (best, res)),
                            stretching: opt(STRETCHING, 1),
                            lle: opt(REGIME_LLE, 2),
                        },
                        lle: opt(LLE, 3),
                        max_r: self.float(4, k),
                        rub_fraction: self.float(5, k),
                        convergence: self.convergence(k),
                    },
                    compute_ns: self.long(cols.compute_ns(), k),
                    end_state: (present & END_STATE != 0).then(|| self.data[e.0..e.1].to_vec()),
                }
            }
        };
        Ok(ChunkPoint { index, outcome })
    }

    /// Every point, in record order (one pass over the data).
    pub fn points(&self) -> Result<Vec<ChunkPoint>, RecordError> {
        let cols = self.cols();
        let mut at = [0, self.poincare_bytes, self.poincare_bytes + self.end_bytes];
        (0..self.n)
            .map(|k| {
                let lens = [
                    self.word(cols.rows(), k) as usize * ROW_BYTES,
                    self.word(cols.end_len(), k) as usize,
                    self.word(cols.error_len(), k) as usize,
                ];
                let ranges = [0, 1, 2].map(|c| (at[c], at[c] + lens[c]));
                for c in 0..3 {
                    at[c] += lens[c];
                }
                self.point_at(k, ranges)
            })
            .collect()
    }
}

/// Reads a whole record (at most `max_points` points).
pub fn decode(bytes: &[u8], max_points: usize) -> Result<Vec<ChunkPoint>, RecordError> {
    ChunkView::parse(bytes, max_points)?.points()
}
