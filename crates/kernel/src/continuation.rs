//! Continuation: a point that starts from the final state of its neighbour (issue 12).
//!
//! A continuation sweep follows one attractor along a parameter: each point starts from the
//! whole discrete state the previous point ended in, rather than from rest, so that a branch
//! that coexists with another is tracked instead of jumped over.
//!
//! # What a start state is, and what a point does with it
//!
//! A [`ContinuationState`] is the full discrete state of docs/model.md section 4 at the end of a
//! run: (X, X', Y, Y') and both fractional operators' histories (a CFE filter's input and output
//! rings u, d; a Gruenwald-Letnikov operator's input history). A point started from it:
//!
//! - takes the physical state and both histories as they are, and ignores its own
//!   `model.initial`;
//! - uses the coefficients of its own alpha (and its own h): a continuation along alpha changes
//!   the filter, not its history;
//! - restarts the step counter at k = 0. A run is a whole number of periods, so T = 2 pi m at
//!   the end of one point and T = 0 at the start of the next are the same forcing phase, and
//!   the forcing continues exactly. Continuing a point with the same parameters is therefore
//!   bitwise the same as running it longer;
//! - computes the Lyapunov exponent, if asked, within the point as from rest (the perturbed
//!   trajectory starts at the point's kept window).
//!
//! [`crate::trajectory_from`] recomputes such a point's trajectory on demand from the same
//! state, step for step the run of [`crate::compute_point_from`] (crate::point runs both).
//!
//! A state fits only a point with the same operator (kind, CFE order, GL memory) and the same N
//! (steps per period); any other point refuses it with a [`StateError`] instead of running.
//!
//! A diverged point has no final state ([`crate::compute_point_from`] returns `None`), and in a
//! chain ([`crate::compute_chain`]) the point after it starts again from its own initial conditions with zero
//! histories.
//!
//! A GL operator with full memory (`memory: None`) carries its entire input history, so its
//! state grows by N numbers a period along a chain, without bound ([`state_bytes`] gives the
//! size after one point from rest). A spec should not allow continuation with full-memory GL;
//! with a finite memory L the state holds at most L + 1 inputs an axis.
//!
//! # Encoding (version 1)
//!
//! [`ContinuationState::to_bytes`] writes, all integers and floats little-endian:
//!
//! | offset | size | field |
//! |---|---|---|
//! | 0 | 4 | magic `RSCS` |
//! | 4 | 2 | version, 1 |
//! | 6 | 1 | operator: 1 CFE-Euler, 2 GL with finite memory, 3 GL with full memory |
//! | 7 | 1 | reserved, 0 |
//! | 8 | 8 | CFE order n, or GL memory L (0 for full memory) |
//! | 16 | 8 | N, steps per period |
//! | 24 | 32 | X, X', Y, Y' (f64) |
//! | 56 | | four histories, each a u64 count then that many f64: u of X, d of X, u of Y, d of Y |
//!
//! The CFE rings are newest first (u_{k-1} .. u_{k-n}); the GL input history is oldest first
//! and has no d. Floats are stored by their bits, so NaN payloads and -0.0 survive a round
//! trip. [`ContinuationState::from_bytes`] checks every count against the bytes that remain
//! before it allocates, so a hostile length claim costs nothing, and rejects trailing bytes.

use crate::params::{Numerics, Operator, PointParams};
use crate::rotor::Rotor;

/// The first bytes of every encoded state.
const MAGIC: [u8; 4] = *b"RSCS";
/// The encoding this code writes and reads.
const VERSION: u16 = 1;
/// Bytes before the histories: magic, version, operator, reserved, parameter, N, the state.
const HEADER_BYTES: usize = 4 + 2 + 1 + 1 + 8 + 8 + 4 * 8;
/// The four histories' counts.
const COUNT_BYTES: usize = 4 * 8;

const TAG_CFE: u8 = 1;
const TAG_GL: u8 = 2;
const TAG_GL_FULL: u8 = 3;

/// The full discrete state a point ends in (physical state + both operators' histories), from
/// which the next point of a continuation chain starts.
///
/// Equality is bitwise (every float compared by its bits): two states are equal exactly when a
/// point started from either gives the same bits, so NaN equals the same NaN and -0.0 differs
/// from +0.0.
#[derive(Clone, Debug)]
pub struct ContinuationState {
    /// The operator the histories belong to.
    operator: Operator,
    /// N, steps per period.
    steps_per_period: usize,
    /// (X, X', Y, Y').
    physical: [f64; 4],
    /// The histories in encoding order: u of X, d of X, u of Y, d of Y.
    histories: [Vec<f64>; 4],
}

impl PartialEq for ContinuationState {
    fn eq(&self, other: &ContinuationState) -> bool {
        let bits = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
        };
        self.operator == other.operator
            && self.steps_per_period == other.steps_per_period
            && bits(&self.physical, &other.physical)
            && self
                .histories
                .iter()
                .zip(&other.histories)
                .all(|(a, b)| bits(a, b))
    }
}

impl Eq for ContinuationState {}

impl ContinuationState {
    /// The state a rotor of a point with these numerics is in.
    pub(crate) fn of_rotor(numerics: &Numerics, rotor: &Rotor) -> ContinuationState {
        let [xu, xd] = rotor.op_x.history();
        let [yu, yd] = rotor.op_y.history();
        ContinuationState {
            operator: numerics.operator,
            steps_per_period: numerics.steps_per_period,
            physical: rotor.state,
            histories: [xu.to_vec(), xd.to_vec(), yu.to_vec(), yd.to_vec()],
        }
    }

    /// The rotor a point `p` starts from in this state (step 0, `p`'s coefficients), or why the
    /// state does not fit `p`.
    pub(crate) fn rotor_for(&self, p: &PointParams) -> Result<Rotor, StateError> {
        let want = &p.numerics;
        if self.operator != want.operator || self.steps_per_period != want.steps_per_period {
            return Err(StateError::new(
                StateErrorKind::Mismatch,
                format!(
                    "the state is of {} and N = {}; the point has {} and N = {}",
                    describe(self.operator),
                    self.steps_per_period,
                    describe(want.operator),
                    want.steps_per_period
                ),
            ));
        }
        let mut rotor = Rotor::new(p);
        rotor.state = self.physical;
        let [xu, xd, yu, yd] = &self.histories;
        let fits = rotor.op_x.restore_history(xu, xd) && rotor.op_y.restore_history(yu, yd);
        if !fits {
            // from_bytes validates the lengths, and a state built here has its rotor's, so this
            // is a state of the same numerics whose histories do not fit: refuse, never panic.
            return Err(StateError::new(
                StateErrorKind::Invalid,
                "the histories do not fit the point's operator".to_string(),
            ));
        }
        Ok(rotor)
    }

    /// Whether every number of the state (the physical state and the operator histories) is
    /// finite: a point that did not diverge ends in such a state, so any other is forged.
    pub fn is_finite(&self) -> bool {
        self.physical.iter().all(|v| v.is_finite())
            && self.histories.iter().flatten().all(|v| v.is_finite())
    }

    /// (X, X', Y, Y') of the state.
    pub fn physical(&self) -> [f64; 4] {
        self.physical
    }

    /// The operator whose histories the state holds.
    pub fn operator(&self) -> Operator {
        self.operator
    }

    /// N, the steps per period of the point the state comes from.
    pub fn steps_per_period(&self) -> usize {
        self.steps_per_period
    }

    /// The length of [`Self::to_bytes`].
    pub fn encoded_len(&self) -> usize {
        let numbers: usize = self.histories.iter().map(Vec::len).sum();
        HEADER_BYTES + COUNT_BYTES + 8 * numbers
    }

    /// The versioned little-endian encoding (module documentation).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.encoded_len());
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        let (tag, parameter) = match self.operator {
            Operator::CfeEuler { order } => (TAG_CFE, order),
            Operator::Gl { memory: Some(m) } => (TAG_GL, m),
            Operator::Gl { memory: None } => (TAG_GL_FULL, 0),
        };
        out.push(tag);
        out.push(0);
        out.extend_from_slice(&(parameter as u64).to_le_bytes());
        out.extend_from_slice(&(self.steps_per_period as u64).to_le_bytes());
        for v in self.physical {
            out.extend_from_slice(&v.to_bits().to_le_bytes());
        }
        for h in &self.histories {
            out.extend_from_slice(&(h.len() as u64).to_le_bytes());
            for v in h {
                out.extend_from_slice(&v.to_bits().to_le_bytes());
            }
        }
        debug_assert_eq!(out.len(), self.encoded_len());
        out
    }

    /// Decodes [`Self::to_bytes`]'s encoding. Never panics; allocates at most about the input's
    /// length; refuses anything but a whole, consistent version-1 state.
    pub fn from_bytes(b: &[u8]) -> Result<ContinuationState, StateError> {
        let mut r = Reader { b };
        if b.len() < MAGIC.len() || b[..MAGIC.len()] != MAGIC {
            return Err(StateError::new(
                StateErrorKind::NotAState,
                "the bytes do not start with the magic RSCS".to_string(),
            ));
        }
        r.take(MAGIC.len())?;
        let version = u16::from_le_bytes(r.array()?);
        if version != VERSION {
            return Err(StateError::new(
                StateErrorKind::UnsupportedVersion,
                format!("version {version}; this kernel reads version {VERSION}"),
            ));
        }
        let [tag, reserved] = r.array()?;
        let parameter = r.usize("the operator's parameter")?;
        let operator = match (tag, reserved) {
            (TAG_CFE, 0) => Operator::CfeEuler { order: parameter },
            (TAG_GL, 0) => Operator::Gl {
                memory: Some(parameter),
            },
            (TAG_GL_FULL, 0) if parameter == 0 => Operator::Gl { memory: None },
            _ => {
                return Err(StateError::new(
                    StateErrorKind::Invalid,
                    format!("unknown operator {tag} (reserved {reserved}, parameter {parameter})"),
                ))
            }
        };
        let steps_per_period = r.usize("N")?;
        if steps_per_period == 0 {
            return Err(StateError::new(
                StateErrorKind::Invalid,
                "N = 0 steps per period".to_string(),
            ));
        }
        let mut physical = [0.0; 4];
        for v in &mut physical {
            *v = f64::from_bits(u64::from_le_bytes(r.array()?));
        }
        let mut histories: [Vec<f64>; 4] = Default::default();
        for h in &mut histories {
            let count = r.usize("a history's length")?;
            // Check the claim against what is there before allocating for it.
            let bytes = r.take(count.saturating_mul(8))?;
            *h = bytes
                .chunks_exact(8)
                .map(|c| f64::from_bits(u64::from_le_bytes(c.try_into().unwrap_or([0; 8]))))
                .collect();
        }
        if !r.b.is_empty() {
            return Err(StateError::new(
                StateErrorKind::Invalid,
                format!("{} bytes after the state", r.b.len()),
            ));
        }
        let [xu, xd, yu, yd] = &histories;
        let consistent = match operator {
            Operator::CfeEuler { order } => [xu, xd, yu, yd].iter().all(|h| h.len() == order),
            Operator::Gl { memory } => {
                let cap = memory.map_or(usize::MAX, |m| m.saturating_add(1));
                xd.is_empty() && yd.is_empty() && xu.len() == yu.len() && xu.len() <= cap
            }
        };
        if !consistent {
            return Err(StateError::new(
                StateErrorKind::Invalid,
                format!(
                    "history lengths {}, {}, {}, {} do not fit {}",
                    xu.len(),
                    xd.len(),
                    yu.len(),
                    yd.len(),
                    describe(operator)
                ),
            ));
        }
        Ok(ContinuationState {
            operator,
            steps_per_period,
            physical,
            histories,
        })
    }
}

/// A cursor over the bytes being decoded; every read checks the length first.
struct Reader<'a> {
    b: &'a [u8],
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], StateError> {
        if n > self.b.len() {
            return Err(StateError::new(
                StateErrorKind::Truncated,
                format!("{n} more bytes needed, {} left", self.b.len()),
            ));
        }
        let (head, tail) = self.b.split_at(n);
        self.b = tail;
        Ok(head)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], StateError> {
        let mut a = [0; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }

    fn usize(&mut self, what: &str) -> Result<usize, StateError> {
        let v = u64::from_le_bytes(self.array()?);
        usize::try_from(v).map_err(|_| {
            StateError::new(
                StateErrorKind::Invalid,
                format!("{what} {v} does not fit this machine"),
            )
        })
    }
}

fn describe(op: Operator) -> String {
    match op {
        Operator::CfeEuler { order } => format!("CFE-Euler order {order}"),
        Operator::Gl { memory: Some(m) } => format!("GL memory {m}"),
        Operator::Gl { memory: None } => "GL full memory".to_string(),
    }
}

/// Why a continuation state could not be decoded or used.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StateError {
    kind: StateErrorKind,
    detail: String,
}

/// What kind of [`StateError`] it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum StateErrorKind {
    /// The bytes do not start with the state's magic: not an encoded state.
    NotAState,
    /// An encoding version this kernel does not read.
    UnsupportedVersion,
    /// The bytes end before the state does.
    Truncated,
    /// A field out of range, inconsistent lengths, or bytes after the state.
    Invalid,
    /// A well-formed state of other numerics (operator or N) than the point's.
    Mismatch,
}

impl StateError {
    fn new(kind: StateErrorKind, detail: String) -> StateError {
        StateError { kind, detail }
    }

    /// What kind of error it is.
    pub fn kind(&self) -> StateErrorKind {
        self.kind
    }
}

impl std::fmt::Display for StateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let what = match self.kind {
            StateErrorKind::NotAState => "not a continuation state",
            StateErrorKind::UnsupportedVersion => "unsupported continuation state version",
            StateErrorKind::Truncated => "truncated continuation state",
            StateErrorKind::Invalid => "invalid continuation state",
            StateErrorKind::Mismatch => "continuation state of other numerics",
        };
        write!(f, "{what}: {}", self.detail)
    }
}

impl std::error::Error for StateError {}

/// The encoded size of the state a point with these numerics ends in (for the cost model and
/// limits), in saturating arithmetic: for CFE of order n, 4 n history numbers; for GL with
/// memory L, the most a chain can hold, 2 (L + 1); for GL with full memory, what one point from
/// rest holds, 2 (discard + keep) N with the convergence phase at its cap (a chain grows it
/// without bound).
pub fn state_bytes(numerics: &Numerics) -> usize {
    let numbers = match numerics.operator {
        Operator::CfeEuler { order } => order.saturating_mul(4),
        Operator::Gl { memory: Some(m) } => m.saturating_add(1).saturating_mul(2),
        Operator::Gl { memory: None } => numerics
            .max_periods()
            .saturating_mul(numerics.steps_per_period)
            .saturating_mul(2),
    };
    numbers
        .saturating_mul(8)
        .saturating_add(HEADER_BYTES + COUNT_BYTES)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_as_documented() {
        assert_eq!(HEADER_BYTES, 56);
    }

    #[test]
    fn operator_histories_are_the_rotors() {
        // The state's history layout is the one `restore_history` takes back.
        let p = PointParams::paper(0.5, 1.3);
        let mut rotor = Rotor::new(&p);
        let c = crate::rotor::Coefficients::new(&p);
        let table = crate::rotor::ForcingTable::new(p.numerics.steps_per_period);
        for _ in 0..37 {
            rotor.step(&c, &table, p.numerics.steps_per_period);
        }
        let s = ContinuationState::of_rotor(&p.numerics, &rotor);
        let back = s.rotor_for(&p).expect("same numerics");
        assert_eq!(ContinuationState::of_rotor(&p.numerics, &back), s);
        assert_eq!(back.k, 0);
    }
}
