//! The byte layout of a point's Poincare rows, the one every binary form uses (the stored
//! column, the chunk record, the wire): x, then xdot, y and ydot, each `rows` little-endian
//! f64, so a point's rows are `32 * rows` bytes that come back bitwise.

use rotorsweep_kernel::Poincare;

use crate::RecordError;

/// Bytes a Poincare row takes: four f64.
pub const ROW_BYTES: usize = 32;

/// Appends the rows of `p` to `out` in the layout of this module.
pub fn write_poincare(p: &Poincare, out: &mut Vec<u8>) {
    out.reserve(ROW_BYTES * p.len());
    for column in [&p.x, &p.xdot, &p.y, &p.ydot] {
        for v in column.iter() {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
}

/// The rows of `p` in the layout of this module.
pub fn poincare_bytes(p: &Poincare) -> Vec<u8> {
    let mut out = Vec::new();
    write_poincare(p, &mut out);
    out
}

/// Reads rows back: `bytes` must be four equal arrays of f64 (`rows` of them when given).
pub fn poincare_from_bytes(bytes: &[u8], rows: Option<usize>) -> Result<Poincare, RecordError> {
    let n = bytes.len() / ROW_BYTES;
    if !bytes.len().is_multiple_of(ROW_BYTES) || rows.is_some_and(|r| r != n) {
        return Err(RecordError::at(
            "poincare",
            match rows {
                Some(r) => format!("{} bytes are not {r} Poincare rows", bytes.len()),
                None => format!(
                    "{} bytes are not four equal arrays of 8-byte floats",
                    bytes.len()
                ),
            },
        ));
    }
    let column = |c: usize| -> Vec<f64> {
        bytes[c * 8 * n..(c + 1) * 8 * n]
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().expect("8-byte chunk")))
            .collect()
    };
    Ok(Poincare {
        x: column(0),
        xdot: column(1),
        y: column(2),
        ydot: column(3),
    })
}

/// The value of each hex digit (lower or upper case); 0xff for any other byte.
const HEX_DIGITS: [u8; 256] = {
    let mut t = [0xffu8; 256];
    let mut i = 0;
    while i < 10 {
        t[b'0' as usize + i] = i as u8;
        i += 1;
    }
    let mut i = 0;
    while i < 6 {
        t[b'a' as usize + i] = 10 + i as u8;
        t[b'A' as usize + i] = 10 + i as u8;
        i += 1;
    }
    t
};

/// Decodes hex text (the JSON wire carries bytes so). An iterator with an error check a byte
/// was a fifth of the server's time on reports of Poincare bytes; a table lookup a digit is not.
pub fn bytes_from_hex(text: &str) -> Result<Vec<u8>, String> {
    let digits = text.as_bytes();
    if !digits.len().is_multiple_of(2) {
        return Err(format!(
            "not hex: an odd number of digits ({})",
            digits.len()
        ));
    }
    let mut out = Vec::with_capacity(digits.len() / 2);
    for (k, pair) in digits.chunks_exact(2).enumerate() {
        let (hi, lo) = (HEX_DIGITS[pair[0] as usize], HEX_DIGITS[pair[1] as usize]);
        if (hi | lo) == 0xff {
            return Err(format!(
                "not hex: a character that is not a digit at {}",
                2 * k
            ));
        }
        out.push(hi << 4 | lo);
    }
    Ok(out)
}

/// Lower-case hex text of `bytes` (what [`bytes_from_hex`] reads).
pub fn hex_of(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut out = String::with_capacity(2 * bytes.len());
    for b in bytes {
        out.push(DIGITS[usize::from(b >> 4)] as char);
        out.push(DIGITS[usize::from(b & 15)] as char);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_round_trip_bitwise() {
        let p = Poincare {
            x: vec![-0.0, 1.5],
            xdot: vec![f64::MIN_POSITIVE / 3.0, f64::MAX],
            y: vec![f64::NAN, -1.0],
            ydot: vec![1e-300, 2.0],
        };
        let b = poincare_bytes(&p);
        assert_eq!(b.len(), 64);
        let back = poincare_from_bytes(&b, Some(2)).unwrap();
        for (a, c) in [
            (&p.x, &back.x),
            (&p.xdot, &back.xdot),
            (&p.y, &back.y),
            (&p.ydot, &back.ydot),
        ] {
            let a: Vec<u64> = a.iter().map(|v| v.to_bits()).collect();
            let c: Vec<u64> = c.iter().map(|v| v.to_bits()).collect();
            assert_eq!(a, c);
        }
        assert!(poincare_from_bytes(&b, Some(3)).is_err());
        assert!(poincare_from_bytes(&b[..63], None).is_err());
        assert!(poincare_from_bytes(&[], Some(0)).unwrap().is_empty());
    }

    #[test]
    fn hex_round_trips_and_refuses_what_is_not_hex() {
        let bytes: Vec<u8> = (0..=255).collect();
        assert_eq!(bytes_from_hex(&hex_of(&bytes)).unwrap(), bytes);
        assert_eq!(bytes_from_hex("0aFF").unwrap(), vec![10, 255]);
        assert!(bytes_from_hex("abc").is_err());
        assert!(bytes_from_hex("zz").is_err());
        assert!(bytes_from_hex("é0").is_err());
    }
}
