//! SCOTS v0.2 `StaticController` text files (`.scs`): [`files`] writes a [`Controller`] as one
//! or more of them, [`parse`] reads such a file back (ours, or one written by SCOTS itself).
//!
//! # The format, as SCOTS v0.2 writes it
//!
//! SCOTS (Rungger & Zamani) writes a controller with `scots::write_to_file(const
//! StaticController&, name)` (`src/InputOutput.hh`) through its `FileWriter`
//! (`src/FileHandler.hh`), into `name.scs`. Every line ends in `\n`, and every winning-domain
//! row in a space (not visible below). For `specs/boost_coarse.sw` (two state variables, two
//! modes):
//!
//! ```text
//! #SCOTS:v0.2
//! #TYPE:STATICCONTROLLER
//! #SCOTS:STATE_SPACE
//! #TYPE:UNIFORMGRID
//! #MEMBER:DIM
//! 2
//! #VECTOR:ETA
//! #BEGIN:2
//! 0.024999999999999998
//! 0.024999999999999998
//! #END
//! #VECTOR:LOWER_LEFT
//! #BEGIN:2
//! 1.2999999999999998
//! 5.6999999999999993
//! #END
//! #VECTOR:UPPER_RIGHT
//! #BEGIN:2
//! 1.7
//! 5.7999999999999998
//! #END
//! #SCOTS:INPUT_SPACE
//! #TYPE:UNIFORMGRID
//! #MEMBER:DIM
//! 1
//! #VECTOR:ETA
//! #BEGIN:1
//! 1
//! #END
//! #VECTOR:LOWER_LEFT
//! #BEGIN:1
//! 1
//! #END
//! #VECTOR:UPPER_RIGHT
//! #BEGIN:1
//! 2
//! #END
//! #TYPE:WINNINGDOMAIN
//! #SCOTS:i (state) j_0 ... j_n (valid inputs)
//! #MATRIX:DATA
//! #BEGIN:85 2
//! 10 1
//! …
//! 23 0 1
//! …
//! #END
//! ```
//!
//! - Vector entries are doubles printed by a C++ stream at
//!   `std::setprecision(std::numeric_limits<double>::max_digits10)` = 17 significant digits in
//!   the default float field, i.e. C's `%.17g` ([`format_g17`]): `0.2` is
//!   `0.20000000000000001`, `10` is `10`, `0.0005` is `0.00050000000000000001`, `1e-7` is
//!   `9.9999999999999995e-08`. Seventeen digits read back to the same double.
//! - `#BEGIN:N M` gives the number of states of the state grid N (all of them, not only the
//!   winning ones) and the number of inputs M. Then one row per **winning** state, in
//!   increasing state index: the index, a space, and each valid input index followed by a space
//!   (so every row ends in a space, as SCOTS writes it), increasing. Losing states have no row.
//! - SCOTS also writes a second form, `#BEGIN:N 1` with rows `i j` (no trailing space), when its
//!   winning domain holds one input per state (reachability games); [`parse`] reads it too, and
//!   this module never writes it (a reach-avoid controller of ours may allow several modes).
//!
//! A SCOTS `UniformGrid` has the origin as a grid point; its points are `first + k·eta` per
//! dimension, indexed with the **first dimension varying fastest** (`xtoi`/`itox`: index
//! `Σ k_i·NN_i`, `NN_0 = 1`, `NN_i = NN_{i−1}·points_{i−1}`). `LOWER_LEFT` is the first grid
//! point and `UPPER_RIGHT` the last one.
//!
//! # The mapping
//!
//! - **State grid.** Our lattice (spacing h = [`Controller::spacing`], indices
//!   `lo[i] ..= lo[i] + shape[i] − 1` per axis, point k at k·h) is the UniformGrid with ETA = h
//!   in every dimension, LOWER_LEFT = lo·h and UPPER_RIGHT = (lo + shape − 1)·h (each computed
//!   as index × h in f64, our lattice's coordinates). SCOTS's reader widens these bounds by
//!   ETA/4 and rounds to the grid through the origin, which gives back `shape` points per axis
//!   starting at index `lo` ([`Grid::points`], [`Grid::first_index`] implement that rule), so
//!   SCOTS's grid index of a point is our flat point index q.
//! - **Input grid.** The modes 0 … m−1 are the 1-D UniformGrid ETA = 1, LOWER_LEFT = 1,
//!   UPPER_RIGHT = m: SCOTS input index j is mode index p (input value p + 1, the way SCOTS's
//!   own DC-DC boost example numbers its two switch positions).
//! - **Rows.** State q has a row iff it is winning; its inputs are the allowed modes.
//! - **Dwell time.** With dwell time N, a state is (q, p, i). A SCOTS StaticController has no
//!   memory, so there is one file per (current mode p, counter i): its state q is our symbolic
//!   state [`Controller::state_index`]`(q, p, i)`. [`files`] returns them p-major, i minor, with
//!   the file-name suffix `_mode<name>_i<i>` (mode *name*, not index), e.g. `_mode1_i3`; without
//!   dwell time there is one file, suffix `""`. SCOTS appends `.scs` to the names it is given.
//!
//! Nothing else of the controller (spec hash, ε, τs, semantics, steps to target) has a place in
//! the format and none is written.
//!
//! # Reading
//!
//! [`parse`] reads exactly the layout above, line by line (trailing blanks and `\r` ignored,
//! blank lines after the final `#END` allowed), and never panics: every number is checked
//! (finite, positive ETA, LOWER_LEFT ≤ UPPER_RIGHT, vector lengths = DIM, N = points of the
//! state grid, M = points of the input grid unless M = 1, indices in range, no state or input
//! repeated, at least one input per row) and nothing is allocated beyond what the text holds.

use std::fmt::Write as _;

use crate::closed_loop::controller::Controller;

/// The first line of every SCOTS v0.2 file.
pub const VERSION_LINE: &str = "#SCOTS:v0.2";

/// The comment line SCOTS writes before a winning domain's matrix.
pub const WINNING_DOMAIN_TEXT: &str = "#SCOTS:i (state) j_0 ... j_n (valid inputs)";

/// A SCOTS `UniformGrid` as written in the file.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    pub eta: Vec<f64>,
    pub lower_left: Vec<f64>,
    pub upper_right: Vec<f64>,
}

impl Grid {
    pub fn dim(&self) -> usize {
        self.eta.len()
    }

    /// (index of the first point, points) per dimension, as SCOTS's reader rebuilds the grid.
    fn axes(&self) -> Result<Vec<(i64, u64)>, String> {
        let n = self.dim();
        if n == 0 || self.lower_left.len() != n || self.upper_right.len() != n {
            return Err("ETA, LOWER_LEFT and UPPER_RIGHT must have DIM ≥ 1 entries".to_string());
        }
        (self.eta.iter().zip(&self.lower_left).zip(&self.upper_right))
            .map(|((&eta, &ll), &ur)| scots_axis(ll, ur, eta))
            .collect()
    }

    /// Grid points per dimension, as SCOTS's `read_from_file(UniformGrid&)` reconstructs them.
    pub fn points(&self) -> Result<Vec<u64>, String> {
        Ok(self.axes()?.into_iter().map(|a| a.1).collect())
    }

    /// The index (multiple of ETA from the origin) of the first grid point per dimension.
    pub fn first_index(&self) -> Result<Vec<i64>, String> {
        Ok(self.axes()?.into_iter().map(|a| a.0).collect())
    }

    /// Total grid points (product of [`Grid::points`]), if it fits in 64 bits.
    pub fn size(&self) -> Result<u64, String> {
        self.points()?
            .iter()
            .try_fold(1u64, |acc, &n| acc.checked_mul(n))
            .ok_or_else(|| "the grid has more than 2^64 points".to_string())
    }
}

/// A StaticController read from a SCOTS file.
#[derive(Clone, Debug, PartialEq)]
pub struct ParsedController {
    pub state_grid: Grid,
    pub input_grid: Grid,
    /// N and M of `#BEGIN:N M`.
    pub states: u64,
    pub inputs: u64,
    /// Per winning state, by increasing state index: (state index, its valid input indices,
    /// increasing).
    pub winning: Vec<(u64, Vec<u64>)>,
}

/// The SCOTS files of `c`: (file-name suffix, contents). One file with suffix `""` without
/// dwell time; with dwell time N one per (mode p, counter i), suffix `_mode<name>_i<i>`.
pub fn files(c: &Controller) -> Vec<(String, String)> {
    match c.dwell_steps {
        None => vec![(String::new(), write_plane(c, 0, 0))],
        Some(n) => {
            let mut out = Vec::with_capacity(c.modes() * n as usize);
            for (p, name) in c.mode_names.iter().enumerate() {
                for i in 0..n as usize {
                    out.push((format!("_mode{name}_i{i}"), write_plane(c, p, i)));
                }
            }
            out
        }
    }
}

/// Writes the SCOTS files of `c` to `path` (what `swc synth -o ctrl.scs` writes): `path`
/// itself without dwell time; with dwell time one file per (current mode, counter), the suffix
/// of [`files`] before the extension (ctrl_mode1_i3.scs). Returns the files written.
pub fn write_files(
    c: &Controller,
    path: &std::path::Path,
) -> Result<Vec<std::path::PathBuf>, String> {
    if let Some(g) = &c.cells {
        on_scots_grid(g, &c.state_names)?;
    }
    let mut written = Vec::new();
    for (suffix, text) in files(c) {
        let target = super::with_suffix(path, &suffix);
        super::write_atomic(&target, text.as_bytes())
            .map_err(|e| format!("cannot write `{}`: {e}", target.display()))?;
        written.push(target);
    }
    Ok(written)
}

/// Whether SCOTS can hold a controller on the cells `g`: its grids run through the origin (a
/// grid point every ETA from 0, `UniformGrid`'s constructor rounds its bounds onto them), so
/// each cell's centre must be a multiple of its width — origin/w + ½ an integer, within 10⁻⁹
/// — for SCOTS's reader to rebuild the cells (SCOTS's own examples are laid out so).
pub fn on_scots_grid(g: &crate::lattice::CellGrid, names: &[String]) -> Result<(), String> {
    for i in 0..g.dimension() {
        let t = g.origin[i] / g.widths[i] + 0.5;
        if (t - t.round()).abs() > 1e-9 {
            return Err(format!(
                "SCOTS's grids run through the origin, and the centres of the cells of `{}` (from {} in steps of {}) are not multiples of the width: shift its domain by {} to write a SCOTS file",
                names.get(i).map_or("?", |s| s.as_str()),
                crate::numfmt::num(g.centre(i, 0)),
                crate::numfmt::num(g.widths[i]),
                crate::numfmt::num((t.round() - t) * g.widths[i]),
            ));
        }
    }
    Ok(())
}

/// SCOTS's state grid of `c`: its ETA (h, or the cells' widths) and its first and last grid
/// points (the lattice's corners, or the corner cells' centres); dtControl's bounds too.
pub fn state_grid(c: &Controller) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = c.dimension();
    let h = c.spacing;
    match &c.cells {
        // On cells SCOTS's grid points are the cells' centres (`on_scots_grid` holds).
        Some(g) => (
            g.widths.clone(),
            (0..n).map(|i| g.centre(i, 0)).collect(),
            (0..n)
                .map(|i| g.centre(i, g.counts[i] as i64 - 1))
                .collect(),
        ),
        None => (
            vec![h; n],
            c.lo.iter().map(|&l| l as f64 * h).collect(),
            (c.lo.iter().zip(&c.shape))
                .map(|(&l, &k)| (l as i128 + k as i128 - 1) as f64 * h)
                .collect(),
        ),
    }
}

/// One StaticController: lattice points q (on cells, the cells), state `c.state_index(q, p, i)`.
fn write_plane(c: &Controller, p: usize, i: usize) -> String {
    let m = c.modes();
    let mut s = String::with_capacity(1024 + c.points() * 8);
    s.push_str(VERSION_LINE);
    s.push('\n');
    s.push_str("#TYPE:STATICCONTROLLER\n");
    let (eta, ll, ur) = state_grid(c);
    write_grid(&mut s, "STATE_SPACE", &eta, &ll, &ur);
    write_grid(&mut s, "INPUT_SPACE", &[1.0], &[1.0], &[m as f64]);
    s.push_str("#TYPE:WINNINGDOMAIN\n");
    s.push_str(WINNING_DOMAIN_TEXT);
    s.push('\n');
    s.push_str("#MATRIX:DATA\n");
    let _ = writeln!(s, "#BEGIN:{} {}", c.points(), m);
    for q in 0..c.points() {
        let st = c.state_index(q, p, i);
        if !c.is_winning(st) {
            continue;
        }
        let _ = write!(s, "{q} ");
        for j in 0..m {
            if c.is_allowed(st, j) {
                let _ = write!(s, "{j} ");
            }
        }
        s.push('\n');
    }
    s.push_str("#END\n");
    s
}

fn write_grid(s: &mut String, space: &str, eta: &[f64], ll: &[f64], ur: &[f64]) {
    let _ = writeln!(s, "#SCOTS:{space}");
    s.push_str("#TYPE:UNIFORMGRID\n");
    let _ = writeln!(s, "#MEMBER:DIM\n{}", eta.len());
    for (name, v) in [("ETA", eta), ("LOWER_LEFT", ll), ("UPPER_RIGHT", ur)] {
        let _ = writeln!(s, "#VECTOR:{name}\n#BEGIN:{}", v.len());
        for &x in v {
            s.push_str(&format_g17(x));
            s.push('\n');
        }
        s.push_str("#END\n");
    }
}

/// A double as C's `printf("%.17g")` (a C++ stream at precision 17) prints it: 17 significant
/// digits, fixed notation for decimal exponents −4 ≤ e < 17 and `d.ddde±XX` otherwise, trailing
/// zeros (and a bare point) removed.
pub fn format_g17(v: f64) -> String {
    const P: i32 = 17;
    if v.is_nan() {
        return if v.is_sign_negative() { "-nan" } else { "nan" }.to_string();
    }
    let sign = if v.is_sign_negative() { "-" } else { "" };
    if v.is_infinite() {
        return format!("{sign}inf");
    }
    if v == 0.0 {
        return format!("{sign}0");
    }
    // 17 significant digits, correctly rounded: d.dddddddddddddddde<exp>.
    let sci = format!("{:.*e}", (P - 1) as usize, v.abs());
    let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
    let strip = |int: &str, frac: &str| {
        let frac = frac.trim_end_matches('0');
        if frac.is_empty() {
            int.to_string()
        } else {
            format!("{int}.{frac}")
        }
    };
    if (-4..P).contains(&exp) {
        let body = if exp >= 0 {
            let (int, frac) = digits.split_at(exp as usize + 1);
            strip(int, frac)
        } else {
            let frac = format!("{}{digits}", "0".repeat((-exp - 1) as usize));
            strip("0", &frac)
        };
        format!("{sign}{body}")
    } else {
        let (int, frac) = digits.split_at(1);
        let esign = if exp < 0 { '-' } else { '+' };
        format!("{sign}{}e{esign}{:02}", strip(int, frac), exp.abs())
    }
}

/// SCOTS's `UniformGrid` construction for one axis after its reader widened the bounds by
/// eta/4: (index of the first point, points).
fn scots_axis(ll: f64, ur: f64, eta: f64) -> Result<(i64, u64), String> {
    // Far below 2^53, so the f64 → integer conversions below are exact and cannot overflow.
    const LIMIT: f64 = (1u64 << 52) as f64;
    if !(eta.is_finite() && eta > 0.0) {
        return Err(format!("ETA {eta} is not a positive number"));
    }
    if !(ll.is_finite() && ur.is_finite()) {
        return Err("a grid bound is not finite".to_string());
    }
    if ll > ur {
        return Err(format!("LOWER_LEFT {ll} is above UPPER_RIGHT {ur}"));
    }
    let lb = ll - eta / 4.0;
    let ub = ur + eta / 4.0;
    let delta = eta / 1e10;
    let signum = |x: f64| {
        if x > 0.0 {
            1i64
        } else if x < 0.0 {
            -1
        } else {
            0
        }
    };
    let (sl, su) = (signum(lb), signum(ub));
    // std::llround: halves away from zero, as f64::round.
    let nl = (lb.abs() / eta + sl as f64 * (0.5 - delta)).round();
    let nu = (ub.abs() / eta - su as f64 * (0.5 - delta)).round();
    if !(nl.is_finite() && nu.is_finite() && nl.abs() < LIMIT && nu.abs() < LIMIT) {
        return Err(format!("the grid [{ll}, {ur}] / {eta} has too many points"));
    }
    let first = sl * nl as i64;
    let count = su * nu as i64 - first + 1;
    if count < 1 {
        return Err(format!("the grid [{ll}, {ur}] / {eta} has no point"));
    }
    Ok((first, count as u64))
}

/// Reads a SCOTS v0.2 StaticController file (see the module docs). Never panics.
pub fn parse(text: &str) -> Result<ParsedController, String> {
    let mut r = Lines::new(text);
    r.expect(VERSION_LINE)?;
    r.expect("#TYPE:STATICCONTROLLER")?;
    r.expect("#SCOTS:STATE_SPACE")?;
    let state_grid = r.grid()?;
    r.expect("#SCOTS:INPUT_SPACE")?;
    let input_grid = r.grid()?;
    r.expect("#TYPE:WINNINGDOMAIN")?;
    r.expect(WINNING_DOMAIN_TEXT)?;
    r.expect("#MATRIX:DATA")?;
    let (no, line) = r.next()?;
    let (states, inputs) = line
        .strip_prefix("#BEGIN:")
        .and_then(|rest| {
            let mut it = rest.split_whitespace();
            let n = it.next()?.parse::<u64>().ok()?;
            let m = it.next()?.parse::<u64>().ok()?;
            it.next().is_none().then_some((n, m))
        })
        .ok_or_else(|| format!("line {no}: expected `#BEGIN:N M`, found `{line}`"))?;
    let state_points = state_grid.size()?;
    if states != state_points {
        return Err(format!(
            "line {no}: N = {states}, but the state grid has {state_points} points"
        ));
    }
    let input_points = input_grid.size()?;
    if inputs == 0 || (inputs != 1 && inputs != input_points) {
        return Err(format!(
            "line {no}: M = {inputs}, but the input grid has {input_points} points"
        ));
    }
    let mut winning: Vec<(u64, Vec<u64>)> = Vec::new();
    loop {
        let (no, line) = r.next()?;
        if line == "#END" {
            break;
        }
        let mut it = line.split_whitespace();
        let index = |s: Option<&str>| s.and_then(|s| s.parse::<u64>().ok());
        let q = index(it.next())
            .ok_or_else(|| format!("line {no}: expected `i j_0 ... j_n`, found `{line}`"))?;
        if q >= states {
            return Err(format!("line {no}: state {q} is not below N = {states}"));
        }
        let mut js = Vec::new();
        for tok in it {
            let j = index(Some(tok))
                .ok_or_else(|| format!("line {no}: `{tok}` is not an input index"))?;
            if j >= input_points || (inputs > 1 && j >= inputs) {
                return Err(format!("line {no}: input {j} is not in the input grid"));
            }
            js.push(j);
        }
        if js.is_empty() {
            return Err(format!("line {no}: state {q} has no input"));
        }
        if inputs == 1 && js.len() > 1 {
            return Err(format!(
                "line {no}: M = 1 but state {q} has {} inputs",
                js.len()
            ));
        }
        js.sort_unstable();
        if js.windows(2).any(|w| w[0] == w[1]) {
            return Err(format!("line {no}: an input is repeated for state {q}"));
        }
        winning.push((q, js));
    }
    if let Some((no, line)) = r.rest_nonblank() {
        return Err(format!("line {no}: `{line}` after the final #END"));
    }
    winning.sort_unstable_by_key(|w| w.0);
    if let Some(w) = winning.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(format!("state {} has two rows", w[0].0));
    }
    Ok(ParsedController {
        state_grid,
        input_grid,
        states,
        inputs,
        winning,
    })
}

/// The lines of a file, numbered from 1, trailing blanks (and `\r`) removed.
struct Lines<'a> {
    it: std::iter::Enumerate<std::str::Lines<'a>>,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str) -> Self {
        Lines {
            it: text.lines().enumerate(),
        }
    }

    fn next(&mut self) -> Result<(usize, &'a str), String> {
        self.it
            .next()
            .map(|(k, l)| (k + 1, l.trim_end()))
            .ok_or_else(|| "unexpected end of file".to_string())
    }

    fn expect(&mut self, want: &str) -> Result<usize, String> {
        let (no, line) = self.next()?;
        if line == want {
            Ok(no)
        } else {
            Err(format!("line {no}: expected `{want}`, found `{line}`"))
        }
    }

    fn rest_nonblank(&mut self) -> Option<(usize, &'a str)> {
        self.it
            .by_ref()
            .map(|(k, l)| (k + 1, l.trim()))
            .find(|(_, l)| !l.is_empty())
    }

    fn value<T: std::str::FromStr>(&mut self, what: &str) -> Result<T, String> {
        let (no, line) = self.next()?;
        line.trim()
            .parse()
            .map_err(|_| format!("line {no}: `{line}` is not a valid {what}"))
    }

    /// `#VECTOR:name`, `#BEGIN:len` (len = dim), len finite doubles, `#END`.
    fn vector(&mut self, name: &str, dim: usize) -> Result<Vec<f64>, String> {
        self.expect(&format!("#VECTOR:{name}"))?;
        let no = self
            .expect(&format!("#BEGIN:{dim}"))
            .map_err(|e| format!("{e} (the {name} vector must have DIM = {dim} entries)"))?;
        let mut v = Vec::with_capacity(dim);
        for _ in 0..dim {
            let x: f64 = self.value("number")?;
            if !x.is_finite() {
                return Err(format!("after line {no}: {name} has a non-finite entry"));
            }
            v.push(x);
        }
        self.expect("#END")?;
        Ok(v)
    }

    /// A UNIFORMGRID block: type, DIM, ETA, LOWER_LEFT, UPPER_RIGHT.
    fn grid(&mut self) -> Result<Grid, String> {
        self.expect("#TYPE:UNIFORMGRID")?;
        self.expect("#MEMBER:DIM")?;
        let dim: usize = self.value("dimension")?;
        // The text must hold 3 vectors of dim lines each: no allocation beyond that.
        if dim == 0 || dim > 1 << 16 {
            return Err(format!("DIM = {dim} is not a usable dimension"));
        }
        let eta = self.vector("ETA", dim)?;
        let lower_left = self.vector("LOWER_LEFT", dim)?;
        let upper_right = self.vector("UPPER_RIGHT", dim)?;
        let grid = Grid {
            eta,
            lower_left,
            upper_right,
        };
        grid.points()?;
        Ok(grid)
    }
}

#[cfg(test)]
mod tests {
    use super::format_g17;

    #[test]
    fn g17_matches_printf() {
        // Values and their `printf("%.17g")` output (glibc), including SCOTS's own files.
        let cases: [(f64, &str); 14] = [
            (0.2, "0.20000000000000001"),
            (10.0, "10"),
            (0.0, "0"),
            (-0.0, "-0"),
            (-f64::from_bits(3.4f64.to_bits() + 1), "-3.4000000000000004"),
            (0.0005, "0.00050000000000000001"),
            (1.1505, "1.1505000000000001"),
            (1e-7, "9.9999999999999995e-08"),
            (1e17, "1e+17"),
            (1.2345678901234568e17, "1.2345678901234568e+17"),
            (1e16, "10000000000000000"),
            (0.0001, "0.0001"),
            (2.0, "2"),
            (1e300, "1.0000000000000001e+300"),
        ];
        for (v, want) in cases {
            assert_eq!(format_g17(v), want, "{v:e}");
        }
    }
}
