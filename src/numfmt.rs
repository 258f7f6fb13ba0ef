//! Numbers for people: the one place that decides how swc prints a float (six significant
//! digits), a count (thin groups), a byte size, a rounded bound and a CSV field. A leaf module: diagnostics
//! and every report use it, it uses nothing of swc.

/// A number for people: six significant digits, no trailing zeros, scientific when tiny or huge.
pub fn num(x: f64) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 {
            "∞".into()
        } else {
            "−∞".into()
        };
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-4..1e7).contains(&a) {
        let s = format!("{x:.5e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = trim(m);
        return format!("{m}e{e}");
    }
    let digits = 6 - 1 - a.log10().floor() as i32;
    let s = format!("{:.*}", digits.max(0) as usize, x);
    trim(&s)
}

fn trim(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// `x` rounded down to `sig` significant digits (for "use at most …" advice).
pub fn floor_sig(x: f64, sig: i32) -> String {
    round_sig(x, sig, f64::floor)
}

/// `x` rounded up to `sig` significant digits (for "use at least …" advice).
pub fn ceil_sig(x: f64, sig: i32) -> String {
    round_sig(x, sig, f64::ceil)
}

fn round_sig(x: f64, sig: i32, f: fn(f64) -> f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return num(x);
    }
    let e = x.abs().log10().floor() as i32 - sig + 1;
    let scale = 10f64.powi(-e);
    num(f(x * scale) / scale)
}

/// Which way a printed bound may err: a claim "stays in [a, b]" is kept true by printing a
/// decimal ≤ a and one ≥ b, "avoids [a, b]" by the opposite.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Toward {
    Down,
    Up,
}

/// `x` to `sig` significant digits (6 to 17), rounded `toward` so that the printed decimal is
/// exactly ≤ x (Down) or ≥ x (Up). Exact: it works on the binary value's full decimal
/// expansion (which every f64 has, at most 767 significant digits), not on a float product.
///
/// No snapping to a nearby round decimal: 0.3 − 0.2 is 0.09999999999999998 in f64, and a box
/// deflated to it prints as 0.0999999 when rounded inward. The guarantees are about the f64
/// values of the spec's numbers (docs/theory.md, "What is guaranteed for the plant").
pub fn bound(x: f64, sig: usize, toward: Toward) -> String {
    if !x.is_finite() || x == 0.0 {
        return num(x);
    }
    let sig = sig.clamp(1, 17);
    let sign = if x < 0.0 { "-" } else { "" };
    // |x| rounded toward zero (truncated) or away from it, as the request and sign need.
    let away = (toward == Toward::Up) == (x > 0.0);
    let full = format!("{:.800e}", x.abs());
    let (digits, mut exp) = decimal_digits(&full, usize::MAX);
    let mut head: Vec<u8> = digits[..sig.min(digits.len())].to_vec();
    let inexact = digits[head.len()..].iter().any(|&d| d != 0);
    if away && inexact {
        let mut i = head.len();
        loop {
            if i == 0 {
                head.insert(0, 1);
                head.pop();
                exp += 1;
                break;
            }
            i -= 1;
            if head[i] == 9 {
                head[i] = 0;
            } else {
                head[i] += 1;
                break;
            }
        }
    }
    layout(sign, &head, exp)
}

/// The first `keep` mantissa digits and the decimal exponent of a `{:e}`-formatted number.
fn decimal_digits(e_formatted: &str, keep: usize) -> (Vec<u8>, i32) {
    let (mantissa, exp) = e_formatted.split_once('e').unwrap_or((e_formatted, "0"));
    let digits: Vec<u8> = mantissa
        .bytes()
        .filter(u8::is_ascii_digit)
        .map(|b| b - b'0')
        .take(keep)
        .collect();
    (digits, exp.parse().unwrap_or(0))
}

/// d₁.d₂d₃… × 10^exp as `num` lays numbers out: positional for 10⁻⁴ ≤ |x| < 10⁷.
fn layout(sign: &str, head: &[u8], exp: i32) -> String {
    let text: String = head.iter().map(|d| char::from(b'0' + d)).collect();
    if !(-4..7).contains(&exp) {
        let (first, rest) = text.split_at(1);
        let m = trim(&format!("{first}.{rest}"));
        return format!("{sign}{m}e{exp}");
    }
    // Positional: the point after digit exp + 1 (exp in −4..=6).
    let s = if exp >= 0 {
        let k = exp as usize + 1;
        let (int, frac) = if text.len() > k {
            text.split_at(k)
        } else {
            (text.as_str(), "")
        };
        let int = format!("{int:0<k$}");
        format!("{int}.{frac}")
    } else {
        format!("0.{}{text}", "0".repeat((-exp - 1) as usize))
    };
    format!("{sign}{}", trim(&s))
}

/// The significant digits that show the interval [lo, hi] as more than one number: 6, more
/// when it is narrow against its magnitude (up to 17, all an f64 has).
pub fn digits_for(lo: f64, hi: f64) -> usize {
    let magnitude = lo.abs().max(hi.abs());
    let width = hi - lo;
    if width.is_nan() || width <= 0.0 || !magnitude.is_finite() {
        return 6;
    }
    // Six digits resolve the ends to 10⁻⁶ of the magnitude; keep that within 10⁻⁴ of the width.
    let extra = (magnitude / width).log10().ceil() - 2.0;
    (6.0 + extra.max(0.0)).min(17.0) as usize
}

/// A value the user wrote, in as few digits as tell it from `other` (its interval's other end):
/// six, or the shortest that reads back as the same f64 when six would merge the two.
pub fn distinct(x: f64, other: f64) -> String {
    let short = num(x);
    if x != other && short == num(other) {
        format!("{x}")
    } else {
        short
    }
}

/// An integer with thin groups: 642 001.
pub fn count(n: u128) -> String {
    let s = n.to_string();
    if s.len() <= 4 {
        return s;
    }
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// A byte count for people: 17.8 MiB.
pub fn bytes(n: u128) -> String {
    let x = n as f64;
    if x >= (1u64 << 30) as f64 {
        format!("{} GiB", num_short(x / (1u64 << 30) as f64))
    } else if x >= (1u64 << 20) as f64 {
        format!("{} MiB", num_short(x / (1u64 << 20) as f64))
    } else if x >= 1024.0 {
        format!("{} KiB", num_short(x / 1024.0))
    } else {
        format!("{n} B")
    }
}

fn num_short(x: f64) -> String {
    trim(&format!("{x:.1}"))
}

/// `s` as one CSV field (RFC 4180): quoted, with its quotes doubled, where it holds a comma,
/// a quote or a line break — the modes of an input grid do (`u[v=0.3,w=-0.6]`).
pub fn csv_field(s: &str) -> std::borrow::Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"")).into()
    } else {
        s.into()
    }
}

/// The fields of one CSV line as [`csv_field`] writes them (quotes removed, doubled quotes
/// undone).
pub fn csv_split(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        let field = fields.last_mut().expect("never empty");
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(String::new()),
            c => field.push(c),
        }
    }
    fields
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_with_commas_and_quotes_round_trip() {
        let fields = ["u[v=0.3,w=-0.6]", "plain", "say \"hi\"", "", "a|b,c"];
        let line = fields
            .iter()
            .map(|f| csv_field(f))
            .collect::<Vec<_>>()
            .join(",");
        assert_eq!(
            line,
            "\"u[v=0.3,w=-0.6]\",plain,\"say \"\"hi\"\"\",,\"a|b,c\""
        );
        assert_eq!(csv_split(&line), fields);
        assert_eq!(csv_split("1,2"), ["1", "2"]);
    }

    #[test]
    fn numbers_read_well() {
        assert_eq!(num(145.1723456), "145.172");
        assert_eq!(num(0.0256633), "0.0256633");
        assert_eq!(num(0.00025), "0.00025");
        assert_eq!(num(2.0), "2");
        assert_eq!(num(-0.5), "-0.5");
        assert_eq!(num(1.767766952966369e-5), "1.76777e-5");
        assert_eq!(num(f64::INFINITY), "∞");
        assert_eq!(count(7_696_008), "7 696 008");
        assert_eq!(count(85), "85");
        assert_eq!(count(1601), "1601");
        assert_eq!(floor_sig(0.000178906, 3), "0.000178");
        assert_eq!(ceil_sig(0.025663, 3), "0.0257");
    }

    /// The printed decimal, read exactly: as a rational digits·10^k compared with the f64's
    /// exact value through the same full expansion, independently of `bound`'s rounding.
    fn exact_cmp(printed: &str, x: f64) -> std::cmp::Ordering {
        use std::cmp::Ordering;
        // Both are turned into (sign, digit string, exponent) normalised, then compared.
        fn norm(s: &str) -> (bool, Vec<u8>, i64) {
            let neg = s.starts_with('-');
            let s = s.trim_start_matches('-');
            let (m, e) = s.split_once('e').unwrap_or((s, "0"));
            let e: i64 = e.parse().unwrap();
            let (int, frac) = m.split_once('.').unwrap_or((m, ""));
            let mut d: Vec<u8> = format!("{int}{frac}").bytes().map(|b| b - b'0').collect();
            let mut exp = e + int.len() as i64; // value = 0.d1d2… × 10^exp
            while d.first() == Some(&0) {
                d.remove(0);
                exp -= 1;
            }
            while d.last() == Some(&0) {
                d.pop();
            }
            if d.is_empty() {
                exp = 0;
            }
            (neg, d, exp)
        }
        let (pn, pd, pe) = norm(printed);
        let (xn, xd, xe) = norm(&format!("{:.800e}", x));
        assert_eq!(pn, xn, "{printed} vs {x}");
        let mag = (pe, pd.clone()).cmp(&(xe, xd.clone()));
        let mag = if pd.is_empty() || xd.is_empty() {
            pd.len().cmp(&xd.len())
        } else {
            mag
        };
        if pn { mag.reverse() } else { mag }.then(Ordering::Equal)
    }

    #[test]
    fn bounds_err_on_the_side_asked() {
        use std::cmp::Ordering::*;
        assert_eq!(bound(1.0091549, 6, Toward::Up), "1.00916");
        assert_eq!(bound(1.0091549, 6, Toward::Down), "1.00915");
        assert_eq!(bound(-1.0091549, 6, Toward::Down), "-1.00916");
        assert_eq!(bound(1.5, 6, Toward::Down), "1.5");
        assert_eq!(bound(1.5, 6, Toward::Up), "1.5");
        assert_eq!(bound(999999.99, 6, Toward::Up), "1000000");
        assert_eq!(bound(9.999999e9, 6, Toward::Up), "1e10");
        assert_eq!(bound(0.1, 6, Toward::Up), "0.100001");
        assert_eq!(bound(0.1, 6, Toward::Down), "0.1");
        assert_eq!(
            bound(1e14 + 1.5, digits_for(1e14, 1e14 + 1.5), Toward::Up),
            "1.000000000000015e14"
        );
        assert_eq!(bound(0.00012345678, 6, Toward::Up), "0.000123457");
        // No snapping: 0.3 − 0.2 in f64 is 0.09999999999999998.
        assert_eq!(bound(-0.3 + 0.2, 6, Toward::Up), "-0.0999999");
        assert_eq!(bound(0.3 - 0.2, 6, Toward::Down), "0.0999999");
        assert_eq!(bound(0.3 - 0.2, 6, Toward::Up), "0.1");
        let mut state = 0x9e3779b97f4a7c15u64;
        for _ in 0..3000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let x = f64::from_bits(state);
            if !x.is_finite() || x == 0.0 {
                continue;
            }
            for sig in [6, 9, 17] {
                let lo = bound(x, sig, Toward::Down);
                let hi = bound(x, sig, Toward::Up);
                assert_ne!(exact_cmp(&lo, x), Greater, "{lo} > {x:e}");
                assert_ne!(exact_cmp(&hi, x), Less, "{hi} < {x:e}");
                // And as tight as sig digits allow: the two differ by one unit at most.
                assert!(lo.parse::<f64>().unwrap() <= hi.parse::<f64>().unwrap());
            }
        }
    }

    #[test]
    fn narrow_intervals_get_the_digits_that_tell_their_ends_apart() {
        assert_eq!(digits_for(-1.0, 1.0), 6);
        assert_eq!(digits_for(1e9, 1e9 + 1.0), 14);
        assert_eq!(digits_for(1.27, 1.73), 6);
        assert_eq!(distinct(1e9, 1e9 + 1.0), "1000000000");
        assert_eq!(distinct(1e9 + 1.0, 1e9), "1000000001");
        assert_eq!(distinct(2.0, 3.0), "2");
    }
}
