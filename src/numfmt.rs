//! Numbers for people: the one place that decides how swc prints a float (six significant
//! digits), a count (thin groups), a byte size and a rounded bound. A leaf module: diagnostics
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
