//! Numbers as rcssserver reads and writes them.
//!
//! rcssserver prints doubles with C++'s default stream format: `%g` with 6 significant
//! digits, so `-0`, `1e-06`, `13.3333` and `2.47417e-25` all appear on the wire. It reads
//! them with `strtod`/`%lf`. Reading uses `fast-float2` (correctly rounded, like strtod);
//! writing is [`write_g6`], which reproduces `%g` exactly: shortest round-trip digits from
//! `ryu` when they have at most 6 significant digits (then `%g` prints exactly those), and
//! Rust's correctly rounded `{:.5e}` otherwise (half-to-even on exact ties, as glibc).

/// Parse a complete number token. Non-finite values (`nan`, `inf`) are refused, as
/// rcssserver's command parser refuses them (`(turn nan)` gets `illegal_command_form`).
#[inline]
pub fn parse_f64(tok: &[u8]) -> Option<f64> {
    if let Some(v) = parse_short_decimal(tok) {
        return Some(v);
    }
    match fast_float2::parse::<f64, _>(tok) {
        Ok(v) if v.is_finite() => Some(v),
        _ => None,
    }
}

/// Powers of ten that are exact in an f64.
pub(crate) const POW10: [f64; 16] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
];

/// The fast path for what rcssserver mostly sends: `-12.34`, at most 15 digits, no
/// exponent. The digits form an exact integer m < 2^53 and 10^k is exact, so the one
/// IEEE division m / 10^k is correctly rounded (Clinger's fast path), i.e. identical to
/// strtod. Anything else returns `None` and goes to the general parser.
#[inline]
fn parse_short_decimal(tok: &[u8]) -> Option<f64> {
    let (neg, rest) = match tok.first()? {
        b'-' => (true, &tok[1..]),
        _ => (false, tok),
    };
    let mut m: u64 = 0;
    let mut digits = 0usize;
    let mut frac: Option<usize> = None;
    for &b in rest {
        match b {
            b'0'..=b'9' => {
                m = m * 10 + u64::from(b - b'0');
                digits += 1;
                if let Some(f) = frac.as_mut() {
                    *f += 1;
                }
            }
            b'.' if frac.is_none() => frac = Some(0),
            _ => return None,
        }
        if digits > 15 {
            return None;
        }
    }
    if digits == 0 {
        return None;
    }
    let v = m as f64 / POW10[frac.unwrap_or(0)];
    Some(if neg { -v } else { v })
}

/// Parse an integer token (optional sign, decimal digits).
#[inline]
pub fn parse_i64(tok: &[u8]) -> Option<i64> {
    let (neg, digits) = match tok.first() {
        Some(b'-') => (true, &tok[1..]),
        Some(b'+') => (false, &tok[1..]),
        _ => (false, tok),
    };
    if digits.is_empty() || digits.len() > 18 {
        return None;
    }
    let mut v: i64 = 0;
    for &b in digits {
        if !b.is_ascii_digit() {
            return None;
        }
        v = v * 10 + i64::from(b - b'0');
    }
    Some(if neg { -v } else { v })
}

/// Append `v` formatted like C++ `std::ostream << double` with the default precision 6
/// (that is, `printf("%g")`).
pub fn write_g6(out: &mut Vec<u8>, v: f64) {
    if v == 0.0 {
        if v.is_sign_negative() {
            out.extend_from_slice(b"-0");
        } else {
            out.push(b'0');
        }
        return;
    }
    if !v.is_finite() {
        out.extend_from_slice(if v.is_nan() {
            b"nan"
        } else if v > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
        return;
    }
    // Integers below 1e6 print as integers: the commonest case on the wire.
    if v.fract() == 0.0 && v.abs() < 1e6 {
        let mut b = itoa::Buffer::new();
        out.extend_from_slice(b.format(v as i64).as_bytes());
        return;
    }
    let mut digits = [0u8; 20];
    let (n, exp) = match fast_digits(v, &mut digits) {
        Some(x) => x,
        None => match shortest_digits(v, &mut digits) {
            Some(x) => x,
            None => rounded_digits(v, &mut digits),
        },
    };
    if v < 0.0 {
        out.push(b'-');
    }
    layout_g(out, &digits[..n], exp);
}

/// Powers of ten from 1e0 to 1e22: all exact in an f64.
const POW10_22: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// |v| rounded to 6 significant digits the quick way, when that is certainly the
/// correct rounding: |v| × 10^(5−e) is one IEEE multiplication or division by an exact
/// power of ten, so it is within half an ulp (below 1e-10 for a value under 10^6) of the
/// exact product; unless its fraction is within 1e-7 of one half, rounding it rounds
/// the exact value the same way. `None` (a near-tie, or |v| beyond 1e±17..27) leaves
/// it to the exact paths. Digits without trailing zeros, and the decimal exponent.
fn fast_digits(v: f64, digits: &mut [u8; 20]) -> Option<(usize, i32)> {
    let a = v.abs();
    // The decimal exponent from the binary one (log10(2) = 0.30103), then corrected
    // against the scaled value below: at most one step either way.
    let e2 = ((a.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    let mut e = (f64::from(e2) * std::f64::consts::LOG10_2).floor() as i32;
    for _ in 0..3 {
        let k = 5 - e;
        let s = match k {
            0..=22 => a * POW10_22[k as usize],
            -22..=-1 => a / POW10_22[(-k) as usize],
            _ => return None,
        };
        if s < 100_000.0 {
            e -= 1;
            continue;
        }
        if s >= 1_000_000.0 {
            e += 1;
            continue;
        }
        let floor = s.floor();
        let frac = s - floor;
        if (frac - 0.5).abs() < 1e-7 {
            return None;
        }
        let mut m = floor as u32 + u32::from(frac > 0.5);
        let mut exp = e;
        if m == 1_000_000 {
            m = 100_000;
            exp += 1;
        }
        let mut n = 6;
        for i in (0..6).rev() {
            digits[i] = b'0' + (m % 10) as u8;
            m /= 10;
        }
        while n > 1 && digits[n - 1] == b'0' {
            n -= 1;
        }
        return Some((n, exp));
    }
    None
}

/// Shortest round-trip significant digits of |v| and the decimal exponent of the first
/// digit, if they number at most 6.
fn shortest_digits(v: f64, digits: &mut [u8; 20]) -> Option<(usize, i32)> {
    let mut buf = ryu::Buffer::new();
    let s = buf.format_finite(v.abs()).as_bytes();
    // ryu prints either "ddd.ddd" or "d.ddde[-]X" (or "1e21" style).
    let (mant, exp_part) = match s.iter().position(|&c| c == b'e') {
        Some(i) => (&s[..i], Some(&s[i + 1..])),
        None => (s, None),
    };
    let mut n = 0usize;
    let mut point_pos: Option<usize> = None;
    let mut first_nonzero: Option<usize> = None; // index into the digit sequence (incl. zeros)
    let mut idx = 0usize;
    for &c in mant {
        if c == b'.' {
            point_pos = Some(idx);
            continue;
        }
        if first_nonzero.is_none() && c == b'0' {
            idx += 1;
            continue;
        }
        if first_nonzero.is_none() {
            first_nonzero = Some(idx);
        }
        if n >= 20 {
            return None;
        }
        digits[n] = c;
        n += 1;
        idx += 1;
    }
    let first = first_nonzero?;
    let point = point_pos.unwrap_or(idx) as i32;
    // Strip trailing zeros from the digit string.
    while n > 1 && digits[n - 1] == b'0' {
        n -= 1;
    }
    if n > 6 {
        return None;
    }
    let mut exp = point - first as i32 - 1;
    if let Some(e) = exp_part {
        let e = std::str::from_utf8(e).ok()?.parse::<i32>().ok()?;
        exp += e;
    }
    Some((n, exp))
}

/// |v| correctly rounded to 6 significant digits.
fn rounded_digits(v: f64, digits: &mut [u8; 20]) -> (usize, i32) {
    let s = format!("{:.5e}", v.abs());
    let b = s.as_bytes();
    let e_at = b.iter().position(|&c| c == b'e').unwrap_or(b.len());
    let mut n = 0;
    for &c in &b[..e_at] {
        if c.is_ascii_digit() {
            digits[n] = c;
            n += 1;
        }
    }
    while n > 1 && digits[n - 1] == b'0' {
        n -= 1;
    }
    let exp = s
        .get(e_at + 1..)
        .and_then(|e| e.parse::<i32>().ok())
        .unwrap_or(0);
    (n, exp)
}

/// `%g` layout of significant digits `d` (no trailing zeros) with decimal exponent `exp`.
fn layout_g(out: &mut Vec<u8>, d: &[u8], exp: i32) {
    if !(-4..6).contains(&exp) {
        out.push(d[0]);
        if d.len() > 1 {
            out.push(b'.');
            out.extend_from_slice(&d[1..]);
        }
        out.push(b'e');
        out.push(if exp < 0 { b'-' } else { b'+' });
        let a = exp.unsigned_abs();
        if a < 10 {
            out.push(b'0');
        }
        let mut b = itoa::Buffer::new();
        out.extend_from_slice(b.format(a).as_bytes());
    } else if exp < 0 {
        out.extend_from_slice(b"0.");
        for _ in 0..(-exp - 1) {
            out.push(b'0');
        }
        out.extend_from_slice(d);
    } else {
        let int_len = exp as usize + 1;
        if d.len() <= int_len {
            out.extend_from_slice(d);
            for _ in d.len()..int_len {
                out.push(b'0');
            }
        } else {
            out.extend_from_slice(&d[..int_len]);
            out.push(b'.');
            out.extend_from_slice(&d[int_len..]);
        }
    }
}

/// Append `v` with the fewest digits that read back as exactly `v` (for client
/// commands: a client's numbers carry full precision, and rcssserver reads them with
/// `strtod`, so nothing is lost in transit).
pub fn write_shortest(out: &mut Vec<u8>, v: f64) {
    if v == 0.0 {
        out.extend_from_slice(if v.is_sign_negative() { b"-0" } else { b"0" });
    } else if v.fract() == 0.0 && v.abs() < 1e15 {
        write_int(out, v as i64);
    } else if v.is_finite() {
        let mut b = ryu::Buffer::new();
        out.extend_from_slice(b.format_finite(v).as_bytes());
    } else {
        write_g6(out, v);
    }
}

/// Append an integer.
#[inline]
pub fn write_int(out: &mut Vec<u8>, v: i64) {
    let mut b = itoa::Buffer::new();
    out.extend_from_slice(b.format(v).as_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g(v: f64) -> String {
        let mut o = Vec::new();
        write_g6(&mut o, v);
        String::from_utf8(o).unwrap()
    }

    #[test]
    fn g6_matches_printf_samples() {
        // Values and their `%g` text, as they appear in the rcssserver fixtures.
        for (v, s) in [
            (0.0, "0"),
            (-0.0, "-0"),
            (52.5, "52.5"),
            (-44.4, "-44.4"),
            (13.333333333, "13.3333"),
            (1.46841e-25, "1.46841e-25"),
            (1e-6, "1e-06"),
            (0.0001, "0.0001"),
            (0.00001, "1e-05"),
            (125.09596, "125.096"),
            (123456.0, "123456"),
            (1234567.0, "1.23457e+06"),
            (1e6, "1e+06"),
            (-0.0126194, "-0.0126194"),
            (0.336, "0.336"),
            (2.62309e-34, "2.62309e-34"),
            (999999.5, "1e+06"),
            (0.1 + 0.2, "0.3"),
            (8000.0, "8000"),
            (130600.0, "130600"),
            (-1797257108.0, "-1.79726e+09"),
        ] {
            assert_eq!(g(v), s, "value {v:e}");
        }
    }

    /// The exact paths alone, as before the quick one (the reference for it).
    fn g_exact(v: f64) -> String {
        let mut digits = [0u8; 20];
        let (n, exp) = match shortest_digits(v, &mut digits) {
            Some(x) => x,
            None => rounded_digits(v, &mut digits),
        };
        let mut o = Vec::new();
        if v < 0.0 {
            o.push(b'-');
        }
        layout_g(&mut o, &digits[..n], exp);
        String::from_utf8(o).unwrap()
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(20_000))]
        /// The quick rounding gives what the exact paths give: any finite double, and
        /// the wire's own kind (a few decimals, near-ties such as 12.34565 included).
        #[test]
        fn g6_quick_path_is_exact(bits in proptest::prelude::any::<u64>(), m in -10_000_000i64..10_000_000, k in 0u32..9, mant in 1.0f64..10.0, ex in -20i32..28) {
            let x = mant * 10f64.powi(ex);
            if x.fract() != 0.0 {
                proptest::prop_assert_eq!(g(x), g_exact(x), "{:e}", x);
            }
            let v = f64::from_bits(bits);
            if v.is_finite() && v != 0.0 && v.fract() != 0.0 {
                proptest::prop_assert_eq!(g(v), g_exact(v), "bits {:#x}", bits);
            }
            let w = m as f64 / 10f64.powi(k as i32);
            if w != 0.0 && w.fract() != 0.0 {
                proptest::prop_assert_eq!(g(w), g_exact(w), "{}/10^{}", m, k);
            }
        }
    }

    #[test]
    fn g6_reparses_within_precision() {
        let mut x = 1.234_567_891e-9_f64;
        while x < 1e12 {
            let s = g(x);
            let back: f64 = s.parse().unwrap();
            assert!(((back - x) / x).abs() < 5e-6, "{x} -> {s}");
            x *= 3.7;
        }
    }

    #[test]
    fn parse_refuses_non_finite() {
        assert_eq!(parse_f64(b"nan"), None);
        assert_eq!(parse_f64(b"inf"), None);
        assert_eq!(parse_f64(b"1e3"), Some(1000.0));
        assert_eq!(parse_f64(b"-0"), Some(-0.0));
        assert!(parse_f64(b"-0").unwrap().is_sign_negative());
        assert_eq!(parse_f64(b"1e-06"), Some(1e-6));
        assert_eq!(parse_f64(b"abc"), None);
        assert_eq!(parse_f64(b""), None);
    }
}
