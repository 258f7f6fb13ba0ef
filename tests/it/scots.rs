//! SCOTS v0.2 StaticController files (`emit::scots`): the golden file of boost_coarse, the round
//! trip SCOTS text → `parse` → the controller's winning set and allowed modes (boost_coarse, and
//! every (mode, counter) file of the dwell example at a coarse precision), SCOTS's one-input
//! form, and malformed files rejected without panicking.

use crate::common;

use swc::closed_loop::controller::Controller;
use swc::driver;
use swc::emit::scots::{self, ParsedController};

use common::spec;

fn synth(text: &str) -> Controller {
    driver::synthesize(text, None, u128::MAX, &mut |_| {})
        .unwrap()
        .controller
}

fn boost_coarse() -> Controller {
    synth(&spec("boost_coarse.sw"))
}

/// The dwell-time example at η = 1/(4√2): lattice spacing 1/4.
fn dwell_coarse() -> Controller {
    let text = spec("dwell.sw");
    let from = "precision eta = 1/(100*sqrt(2))";
    assert!(text.contains(from));
    synth(&text.replace(from, "precision eta = 1/(4*sqrt(2))"))
}

/// `parsed` is the StaticController of plane (p, i) of `c`: same grids (as SCOTS reconstructs
/// them), same winning states, same allowed modes.
fn assert_plane(c: &Controller, parsed: &ParsedController, p: usize, i: usize) {
    let n = c.dimension();
    let h = c.spacing;
    let sg = &parsed.state_grid;
    assert_eq!(sg.eta, vec![h; n]);
    let ll: Vec<f64> = c.lo.iter().map(|&l| l as f64 * h).collect();
    let ur: Vec<f64> = (c.lo.iter().zip(&c.shape))
        .map(|(&l, &k)| (l + k as i64 - 1) as f64 * h)
        .collect();
    assert_eq!(sg.lower_left, ll);
    assert_eq!(sg.upper_right, ur);
    assert_eq!(
        sg.points().unwrap(),
        c.shape,
        "SCOTS's grid has our lattice's points"
    );
    assert_eq!(sg.first_index().unwrap(), c.lo);
    let ig = &parsed.input_grid;
    assert_eq!(ig.eta, vec![1.0]);
    assert_eq!(ig.lower_left, vec![1.0]);
    assert_eq!(ig.upper_right, vec![c.modes() as f64]);
    assert_eq!(ig.points().unwrap(), vec![c.modes() as u64]);
    assert_eq!(parsed.states, c.points() as u64);
    assert_eq!(parsed.inputs, c.modes() as u64);

    let mut rows = parsed.winning.iter().peekable();
    let mut winning = 0;
    for q in 0..c.points() {
        let s = c.state_index(q, p, i);
        let allowed: Vec<u64> = (0..c.modes())
            .filter(|&j| c.is_allowed(s, j))
            .map(|j| j as u64)
            .collect();
        if c.is_winning(s) {
            winning += 1;
            let (rq, js) = rows.next().expect("a row for every winning state");
            assert_eq!(*rq, q as u64, "plane ({p}, {i})");
            assert_eq!(*js, allowed, "state {q}, plane ({p}, {i})");
        } else {
            assert!(
                rows.peek().is_none_or(|r| r.0 != q as u64),
                "losing state {q} has a row"
            );
        }
    }
    assert!(rows.next().is_none());
    assert_eq!(parsed.winning.len(), winning);
}

#[test]
fn boost_coarse_golden_file() {
    let c = boost_coarse();
    let files = scots::files(&c);
    assert_eq!(files.len(), 1);
    let (suffix, text) = &files[0];
    assert_eq!(suffix, "");
    // As SCOTS writes them: one row per winning state, each input followed by a space.
    let rows: Vec<&str> = text
        .lines()
        .skip_while(|l| *l != format!("#BEGIN:{} 2", c.points()))
        .skip(1)
        .take_while(|l| *l != "#END")
        .collect();
    assert_eq!(rows.len(), c.winning_states());
    assert!(rows.iter().all(|r| r.ends_with(' ') && !r.ends_with("  ")));
    assert!(text.ends_with("\n#END\n"));
    insta::assert_snapshot!("scots_boost_coarse", text);
}

#[test]
fn boost_coarse_round_trip() {
    let c = boost_coarse();
    assert!(c.winning_states() > 0);
    let files = scots::files(&c);
    let parsed = scots::parse(&files[0].1).unwrap();
    assert_plane(&c, &parsed, 0, 0);
    assert_eq!(parsed.winning.len(), c.winning_states());
}

#[test]
fn dwell_round_trip_every_mode_and_counter() {
    let c = dwell_coarse();
    let n = c.dwell_steps.expect("dwell time") as usize;
    let files = scots::files(&c);
    assert_eq!(files.len(), c.modes() * n);
    let mut total = 0;
    for p in 0..c.modes() {
        for i in 0..n {
            let (suffix, text) = &files[p * n + i];
            assert_eq!(*suffix, format!("_mode{}_i{i}", c.mode_names[p]));
            let parsed = scots::parse(text).unwrap();
            assert_plane(&c, &parsed, p, i);
            total += parsed.winning.len();
        }
    }
    assert_eq!(files[0].0, "_mode1_i0");
    assert_eq!(total, c.winning_states());
    assert!(total > 0);
}

/// SCOTS's second form (one input per state, written after a reachability game): `#BEGIN:N 1`
/// and rows `i j`, j an index of the whole input grid.
#[test]
fn reads_scots_one_input_form() {
    let text = "#SCOTS:v0.2\n#TYPE:STATICCONTROLLER\n#SCOTS:STATE_SPACE\n#TYPE:UNIFORMGRID\n\
        #MEMBER:DIM\n1\n#VECTOR:ETA\n#BEGIN:1\n0.20000000000000001\n#END\n\
        #VECTOR:LOWER_LEFT\n#BEGIN:1\n-0.40000000000000002\n#END\n\
        #VECTOR:UPPER_RIGHT\n#BEGIN:1\n0.60000000000000009\n#END\n\
        #SCOTS:INPUT_SPACE\n#TYPE:UNIFORMGRID\n#MEMBER:DIM\n1\n#VECTOR:ETA\n#BEGIN:1\n\
        0.29999999999999999\n#END\n#VECTOR:LOWER_LEFT\n#BEGIN:1\n-0.89999999999999991\n#END\n\
        #VECTOR:UPPER_RIGHT\n#BEGIN:1\n0.89999999999999991\n#END\n\
        #TYPE:WINNINGDOMAIN\n#SCOTS:i (state) j_0 ... j_n (valid inputs)\n#MATRIX:DATA\n\
        #BEGIN:6 1\n1 6\n2 0\n4 3\n#END\n";
    let parsed = scots::parse(text).unwrap();
    assert_eq!(parsed.state_grid.points().unwrap(), vec![6]);
    assert_eq!(parsed.state_grid.first_index().unwrap(), vec![-2]);
    assert_eq!(parsed.input_grid.points().unwrap(), vec![7]);
    assert_eq!((parsed.states, parsed.inputs), (6, 1));
    assert_eq!(
        parsed.winning,
        vec![(1, vec![6]), (2, vec![0]), (4, vec![3])]
    );
    // Two inputs in that form, or one beyond the input grid, are rejected.
    assert!(scots::parse(&text.replace("\n2 0\n", "\n2 0 1\n")).is_err());
    assert!(scots::parse(&text.replace("\n1 6\n", "\n1 7\n")).is_err());
}

#[test]
fn malformed_files_are_rejected() {
    let c = boost_coarse();
    let good = scots::files(&c).remove(0).1;
    assert!(scots::parse(&good).is_ok());
    // Blank lines after the end and CRLF line ends are fine.
    assert!(scots::parse(&format!("{good}\n\n")).is_ok());
    assert!(scots::parse(&good.replace('\n', "\r\n")).is_ok());

    let first_row = good
        .lines()
        .skip_while(|l| !l.starts_with("#BEGIN:85 "))
        .nth(1)
        .unwrap()
        .to_string();
    let q: u64 = first_row.split(' ').next().unwrap().parse().unwrap();
    let bad: Vec<(&str, String)> = vec![
        ("empty", String::new()),
        ("not SCOTS", "hello\n".to_string()),
        (
            "other version",
            good.replacen("#SCOTS:v0.2", "#SCOTS:v0.1", 1),
        ),
        (
            "other type",
            good.replacen("STATICCONTROLLER", "TRANSITIONFUNCTION", 1),
        ),
        (
            "NaN in ETA",
            good.replacen("#VECTOR:ETA\n#BEGIN:2\n", "#VECTOR:ETA\n#BEGIN:2\nnan\n", 1),
        ),
        (
            "negative ETA",
            good.replacen("#VECTOR:ETA\n#BEGIN:2\n", "#VECTOR:ETA\n#BEGIN:2\n-", 1),
        ),
        (
            "short vector",
            good.replacen("#VECTOR:ETA\n#BEGIN:2", "#VECTOR:ETA\n#BEGIN:1", 1),
        ),
        (
            "DIM 0",
            good.replacen("#MEMBER:DIM\n2", "#MEMBER:DIM\n0", 1),
        ),
        (
            "huge DIM",
            good.replacen("#MEMBER:DIM\n2", "#MEMBER:DIM\n99999999999", 1),
        ),
        ("wrong N", good.replacen("#BEGIN:85 2", "#BEGIN:86 2", 1)),
        ("wrong M", good.replacen("#BEGIN:85 2", "#BEGIN:85 3", 1)),
        ("M = 0", good.replacen("#BEGIN:85 2", "#BEGIN:85 0", 1)),
        ("N M missing", good.replacen("#BEGIN:85 2", "#BEGIN:85", 1)),
        ("state out of range", good.replacen(&first_row, "85 0 ", 1)),
        (
            "input out of range",
            good.replacen(&first_row, &format!("{q} 2 "), 1),
        ),
        (
            "repeated input",
            good.replacen(&first_row, &format!("{q} 1 1 "), 1),
        ),
        ("no input", good.replacen(&first_row, &format!("{q} "), 1)),
        (
            "negative input",
            good.replacen(&first_row, &format!("{q} -1 "), 1),
        ),
        (
            "repeated row",
            good.replacen(&first_row, &format!("{first_row}\n{first_row}"), 1),
        ),
        ("text in a row", good.replacen(&first_row, "x y", 1)),
        (
            "missing #END",
            good.trim_end().trim_end_matches("#END").to_string(),
        ),
        ("after #END", format!("{good}1 0 \n")),
    ];
    for (what, text) in &bad {
        assert!(text != &good, "{what}: the mutation did not apply");
        let r = scots::parse(text);
        assert!(r.is_err(), "{what}: accepted");
    }

    // Every proper prefix (by lines) is rejected; dropping any single character never panics.
    let lines: Vec<&str> = good.lines().collect();
    for k in 0..lines.len() {
        let prefix = lines[..k].join("\n");
        assert!(
            scots::parse(&prefix).is_err(),
            "prefix of {k} lines accepted"
        );
    }
    for (at, _) in good.char_indices() {
        let mut t = good.clone();
        t.remove(at);
        let _ = scots::parse(&t);
    }
}
