//! Helpers shared by the integration tests: the example specs, the real binary, a seeded
//! generator, a temporary directory. (Each test crate uses a part of them.)
#![allow(dead_code)]

use std::process::Command;

/// A fresh directory `swc-NAME-PID` under Cargo's temporary directory for tests
/// (`target/tmp`), so that nothing is left in the system's /tmp.
pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("swc-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Whether this test build covers `text` in the tests that run every example spec (trees,
/// the two abstractions compared): the default build every spec it certifies, the `sdp` build
/// only the specs that search for a certificate (`quadratic auto`), which only it certifies.
/// The feature adds the search and nothing else (`certify::auto`), so every other spec gives
/// the same results in both builds; CI runs both, and together they cover every spec once.
/// (Those loops took 4.3 min of the `sdp` run, which repeated the default run's work.)
pub fn this_build_covers(text: &str) -> bool {
    !cfg!(feature = "sdp") || text.contains("quadratic auto")
}

/// The text of `specs/NAME`.
pub fn spec(name: &str) -> String {
    std::fs::read_to_string(format!("{}/specs/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// `specs/dwell.sw` at η = 1/(10√2) instead of 1/(100√2): 100 times fewer lattice points.
pub fn dwell_coarse() -> String {
    let text = spec("dwell.sw");
    let fine = "precision eta = 1/(100*sqrt(2))";
    assert!(text.contains(fine));
    text.replace(fine, "precision eta = 1/(10*sqrt(2))")
}

/// Runs the `swc` binary from the crate root: (exit code, stdout, stderr).
pub fn swc(args: &[&str]) -> (i32, String, String) {
    swc_env(args, &[])
}

/// [`swc`] with extra environment variables.
pub fn swc_env(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_swc"))
        .args(args)
        .envs(env.iter().copied())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("running swc");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// xorshift64*: a small seeded generator, so failures reproduce.
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in [0, 1).
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One period of ẋ = A x + b by classical RK4 (400 steps): independent of `flow::affine_flow`.
pub fn rk4(
    a: &nalgebra::DMatrix<f64>,
    b: &nalgebra::DVector<f64>,
    tau: f64,
    x: &[f64],
) -> Vec<f64> {
    let n = x.len();
    let f = |y: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| b[i] + (0..n).map(|j| a[(i, j)] * y[j]).sum::<f64>())
            .collect()
    };
    let steps = 400;
    let h = tau / steps as f64;
    let mut y = x.to_vec();
    for _ in 0..steps {
        let k1 = f(&y);
        let y2: Vec<f64> = (0..n).map(|i| y[i] + h / 2.0 * k1[i]).collect();
        let k2 = f(&y2);
        let y3: Vec<f64> = (0..n).map(|i| y[i] + h / 2.0 * k2[i]).collect();
        let k3 = f(&y3);
        let y4: Vec<f64> = (0..n).map(|i| y[i] + h * k3[i]).collect();
        let k4 = f(&y4);
        for i in 0..n {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    y
}
