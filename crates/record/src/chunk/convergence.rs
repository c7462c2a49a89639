//! The convergence columns of a chunk record (flag 1, the module docs of `chunk`): each
//! point's outcome of the kernel's convergence mode, read and checked in canonical form.

use rotorsweep_kernel::Convergence;

use super::{u32_at, u64_at, ChunkView};
use crate::RecordError;

pub(super) const CONV_PRESENT: u8 = 1;
pub(super) const CONV_CONVERGED: u8 = 2;
pub(super) const CONV_RESIDUAL: u8 = 4;
const CONV_KNOWN: u8 = CONV_PRESENT | CONV_CONVERGED | CONV_RESIDUAL;

impl ChunkView<'_> {
    /// Point k's convergence columns (bits, periods, residual bits), if the record has them.
    pub(super) fn convergence_raw(&self, k: usize) -> Option<(u8, u32, u64)> {
        if self.convergence.is_empty() {
            return None;
        }
        let n = self.n;
        let c = self.convergence;
        Some((c[k], u32_at(&c[n..], k), u64_at(&c[5 * n..], k)))
    }

    pub(super) fn check_convergence(&self, k: usize) -> Result<(), RecordError> {
        let Some((bits, periods, residual)) = self.convergence_raw(k) else {
            return Ok(());
        };
        if bits & !CONV_KNOWN != 0 {
            return Err(RecordError::at(
                "convergence",
                format!("unknown bits {bits:#x}"),
            ));
        }
        if bits & CONV_PRESENT == 0 && (bits != 0 || periods != 0 || residual != 0) {
            return Err(RecordError::at(
                "convergence",
                "a point without a convergence outcome has zero columns",
            ));
        }
        if bits & CONV_RESIDUAL == 0 && residual != 0 {
            return Err(RecordError::at(
                "convergence.residual",
                "an absent value is written as 0",
            ));
        }
        Ok(())
    }

    pub(super) fn convergence(&self, k: usize) -> Option<Convergence> {
        let (bits, periods, residual) = self.convergence_raw(k)?;
        (bits & CONV_PRESENT != 0).then(|| Convergence {
            periods: periods as usize,
            residual: (bits & CONV_RESIDUAL != 0).then(|| f64::from_bits(residual)),
            converged: bits & CONV_CONVERGED != 0,
        })
    }
}
