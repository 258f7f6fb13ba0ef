//! The fixed C text of the controller: the header's documentation, error codes, state and API,
//! and the source's runtime (the prelude, the allowed-mode lookups, the tracking successor, the
//! step functions with and without dwell time, the progress rules of each objective).

pub(super) const HEADER_INTRO: &str = r#" *
 * The closed loop of `swc simulate` (the tracking refinement, lazy policy) for an embedded
 * target: C99, no dynamic allocation, no global mutable state; the caller owns the state.
 *
 * Use: once, swc_init(&s, x0) with the measured initial state; then, at every sampling instant
 * t_k = k*SWC_TAU_S (k = 0, 1, ...), swc_step(&s, x_k, &mode) with the measured state x_k, and
 * apply `mode` during [t_k, t_k+1). The first swc_step after swc_init is at t_0 (pass x0 again).
 *
 * Decisions: the controller keeps a symbolic state (a lattice point q; with a dwell time also
 * the current mode p and the periods i since the last switch). At a call, (1) unless it is the
 * first call after swc_init, it moves the symbolic state to the winning successor of the
 * previous (q, p) nearest the measured x (the successors are the abstraction's: the lattice
 * points within eta of Phi_p q + psi_p); (2) it chooses the mode at the symbolic state: the
 * current one if the controller allows it there, else the allowed mode of smallest index;
 * (3) it remembers it and returns it. These are exactly the decisions of swc's closed loop
 * (src/closed_loop/simulate.rs, Policy::Lazy) fed the same measurements. With a dwell time the returned mode
 * is the one of the symbolic state (a switch takes effect one period after it is chosen), so a
 * mode is always kept for at least SWC_DWELL periods. A reach-avoid controller moves only to
 * successors closer to the target and returns SWC_REACHED once the symbolic state is in it.
 *
 * What is promised (Thm 4.1/4.2 of Girard, Pola, Tabuada): at every sampling instant the plant is
 * within SWC_EPSILON of the symbolic state, which is safe and not avoided. Between sampling
 * instants nothing is promised by the theorems; `swc check` reports a proven excursion bound.
 *
 * Compile as C99 or later with IEEE-754 double arithmetic evaluated in double (no x87 excess
 * precision: not FLT_EVAL_METHOD 1 or 2; e.g. -msse2 -mfpmath=sse on 32-bit x86) and without
 * -ffast-math; link with -lm. Only one generated controller per program (the names are fixed).
 */
"#;

pub(super) const HEADER_ERRORS: &str = r#"
/* Return codes. Every function returns SWC_OK or a negative code, except swc_step, which returns
   the mode (>= 0) on success. On an error the state is left unchanged. */
#define SWC_OK 0
/* A NULL pointer argument. */
#define SWC_ERR_ARGUMENT (-1)
/* The state was not set up by a successful swc_init (or is corrupted). */
#define SWC_ERR_STATE (-2)
/* swc_init: x0 is not finite or its nearest lattice point is outside the controller's domain.
   swc_step: a coordinate of x is not finite or lies farther than SWC_EPSILON plus the spec's
   measurement error ||z|| (plus a margin of 1e-6 relative, for rounding) outside the lattice's box: the plant left the region where the
   controller's guarantee holds. */
#define SWC_ERR_OUTSIDE_DOMAIN (-3)
/* swc_init: the nearest lattice point of x0 is not winning (for any mode, or for the requested
   mode): the controller promises nothing from x0. */
#define SWC_ERR_NOT_WINNING (-4)
/* swc_init_mode: the mode does not exist. */
#define SWC_ERR_NO_SUCH_MODE (-5)
/* swc_step: no allowed mode, or no winning successor (for reach-avoid: none with fewer steps to
   the target): the embedded tables do not belong together (cannot happen for a generated
   controller). */
#define SWC_ERR_STUCK (-6)
/* swc_step: the measured x is farther than SWC_EPSILON plus the spec's measurement error ||z||
   from the (new) symbolic state (what swc's closed loop reports as a violation): the measurements do not follow the model. Compile
   with -DSWC_NO_TRACKING_CHECK to skip this check. */
#define SWC_ERR_TRACKING (-7)
/* Not an error. swc_step of a reach-avoid controller (SWC_REACH 1): the symbolic state is in
   the target: the objective is met at this sampling instant (the measured x is within
   SWC_EPSILON of a target lattice point, and every earlier sampled state was within SWC_EPSILON
   of a safe, non-avoided one). No mode is returned: the controller promises nothing after the
   target (hand over, e.g. to a safety controller). The state records the arrival (the symbolic
   state is the target point) and every later swc_step returns SWC_REACHED. It is returned at
   the latest at the call at t_B, B the steps-to-target of the start. */
#define SWC_REACHED (-8)
"#;

pub(super) const HEADER_STATE: &str = r#"
/* The controller's state, owned by the caller (e.g. a static or an automatic variable); set it
   up with swc_init, do not modify it. */
struct swc_state {
    /* The symbolic state's lattice point: integer indices k (coordinates k*h). */
    int64_t k[SWC_DIM];
    /* Without dwell time: the current mode (the one returned by the last swc_step; after
       swc_init, the initial mode). With dwell time: the symbolic state's mode p, the one applied
       in the current period. */
    int mode;
    /* Periods since the last switch, saturating at SWC_DWELL-1 (always 0 without dwell time). */
    int counter;
    /* After a swc_step: the mode applied in the period that started at that call, and the
       discrete part (mode, counter) of the next symbolic state. */
    int applied;
    int next_mode;
    int next_counter;
    /* 0 until the first swc_step after swc_init. */
    int stepped;
    /* Reach-avoid: 1 once swc_step has returned SWC_REACHED, else 0. */
    int reached;
    /* Set by a successful swc_init (to a fixed nonzero magic value). */
    uint32_t initialized;
};
"#;

pub(super) const HEADER_API: &str = r#"
/* Sets up *s for a closed loop starting at the measured state x0: the symbolic state is the
   lattice point nearest x0 (each index round(x0_j / h), halves away from zero), in the first mode
   whose initial symbolic state (counter 0) is winning.
   Returns SWC_OK, SWC_ERR_ARGUMENT, SWC_ERR_OUTSIDE_DOMAIN or SWC_ERR_NOT_WINNING. */
int swc_init(struct swc_state *s, const double x0[SWC_DIM]);

/* As swc_init, but starting in `mode` (its initial symbolic state must be winning).
   Returns SWC_OK, SWC_ERR_ARGUMENT, SWC_ERR_NO_SUCH_MODE, SWC_ERR_OUTSIDE_DOMAIN or
   SWC_ERR_NOT_WINNING. */
int swc_init_mode(struct swc_state *s, const double x0[SWC_DIM], int mode);

/* One sampling instant: given the measured state x, returns the mode (0 .. SWC_MODES-1) to apply
   during the period that starts now, and stores it in *mode_out if mode_out is not NULL.
   (1) Unless this is the first call after swc_init, the symbolic state advances to the winning
   successor of the previous symbolic state under the previously returned mode that is nearest x
   (x is only known now, so the advance of the previous period happens here). (2) The mode is
   chosen at the symbolic state: the current mode if allowed there, else the allowed mode of
   smallest index (with a dwell time, this chooses the next symbolic state's mode, and the mode
   returned is the symbolic state's). (3) It is remembered and returned.
   Reach-avoid (SWC_REACH 1): in (1) only successors with fewer steps to the target are
   candidates, and if the (new) symbolic state is in the target, swc_step returns SWC_REACHED
   instead of a mode (and keeps doing so); *mode_out is then unchanged.
   Reach-and-stay and recurrence (SWC_OBJECTIVE 2, 3): in (1) only successors with fewer steps
   to the goal are candidates, and at the goal (0 steps) only successors still in it
   (reach-and-stay: the target's invariant part) or any winning one (recurrence: the next
   visit then follows within that successor's steps + 1). The objective is never over: a mode
   is always returned.
   Returns the mode, SWC_REACHED, or SWC_ERR_ARGUMENT, SWC_ERR_STATE, SWC_ERR_OUTSIDE_DOMAIN,
   SWC_ERR_STUCK or SWC_ERR_TRACKING (then *s and *mode_out are unchanged). */
int swc_step(struct swc_state *s, const double x[SWC_DIM], int *mode_out);
"#;

pub(super) const SOURCE_PRELUDE: &str = r#"#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>

/* The decisions compare doubles exactly as swc (Rust, IEEE-754 binary64) does; excess precision
   would change them. FLT_EVAL_METHOD 1 and 2 evaluate double in a wider type, as does N > 64
   (TS 18661-3: to the range and precision of _FloatN); 0, 16, 32, 64 keep double as double. */
#if defined(FLT_EVAL_METHOD) && (FLT_EVAL_METHOD == 1 || FLT_EVAL_METHOD == 2 || FLT_EVAL_METHOD > 64)
#error "swc controller: needs double arithmetic evaluated in double (e.g. FLT_EVAL_METHOD == 0)"
#endif

/* No fused multiply-add: a*b + c must round twice, as in swc. (Each product is also a statement
   of its own, which is enough under ISO C's rules; GCC contracts across statements in its GNU
   modes, hence its pragma.) */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

#define SWC_MAGIC UINT32_C(0x53574331)

"#;

/// What opens the common functions.
pub(super) const SOURCE_ARITHMETIC: &str = r#"/* Note on arithmetic: every product is a statement of its own, so that no compiler contracts
   a*b + c into a fused multiply-add (ISO C permits contraction only within an expression; see
   also the pragmas above); the results are then bit-identical to swc's. */

"#;

/// The table's answers to "allowed?" and "winning?", before [`SOURCE_COMMON`]; with trees,
/// [`ALLOWED_TREE`] instead.
pub(super) const ALLOWED_TABLE: &str = r#"/* Is the symbolic state s (< SWC_STATES) allowed mode p (< SWC_MODES)? */
static int swc_allowed(uint64_t s, int p)
{
    uint64_t b = s * (uint64_t)SWC_MODES + (uint64_t)p;
    return (swc_table[b >> 3] >> (unsigned)(b & 7u)) & 1u;
}

static int swc_winning(uint64_t s)
{
    int p;
    for (p = 0; p < SWC_MODES; p++) {
        if (swc_allowed(s, p)) {
            return 1;
        }
    }
    return 0;
}

"#;

pub(super) const ALLOWED_TREE: &str = r#"/* The leaf set of the tree t (count nodes) at the coordinates c. A generated tree's children come
   after their parent, so the walk ends within count steps. */
static int64_t swc_tree_leaf(const struct swc_node *t, uint32_t count, const int64_t c[SWC_AXES])
{
    uint32_t n = 0, walked;
    for (walked = 0; walked < count && n < count; walked++) {
        if (t[n].axis < 0) {
            return (int64_t)t[n].value;
        }
        n = c[t[n].axis] <= (int64_t)t[n].value ? t[n].low : t[n].low + 1u;
    }
    return 0;
}

/* The coordinates of symbolic state s: its lattice indices, then (with dwell time) p and i. */
static void swc_coordinates(uint64_t s, int64_t c[SWC_AXES])
{
    uint64_t q = s % (uint64_t)SWC_POINTS;
    int j;
    for (j = 0; j < SWC_DIM; j++) {
        c[j] = swc_lo[j] + (int64_t)(q % swc_shape[j]);
        q /= swc_shape[j];
    }
#if SWC_DWELL > 0
    c[SWC_DIM] = (int64_t)(s / (uint64_t)SWC_POINTS / (uint64_t)SWC_DWELL);
    c[SWC_DIM + 1] = (int64_t)(s / (uint64_t)SWC_POINTS % (uint64_t)SWC_DWELL);
#endif
}

static int swc_winning(uint64_t s)
{
    int64_t c[SWC_AXES];
    swc_coordinates(s, c);
    return swc_tree_leaf(swc_winning_tree, SWC_WINNING_NODES, c) == 2;
}

/* Is the symbolic state s (< SWC_STATES) allowed mode p (< SWC_MODES)? The decision leaf's
   modes at a winning state; none at a losing one. */
static int swc_allowed(uint64_t s, int p)
{
    int64_t c[SWC_AXES];
    if (!swc_winning(s)) {
        return 0;
    }
    swc_coordinates(s, c);
#if SWC_MODE_AXIS
    /* A keep tree: p is allowed where the leaf at (s, current mode p) holds p. */
    c[SWC_DIM] = p;
#endif
    return (int)(((uint64_t)swc_tree_leaf(swc_decision, SWC_TREE_NODES, c) >> (unsigned)p) & 1u);
}

"#;

pub(super) const SOURCE_COMMON: &str = r#"/* The lazy policy: `keep` if allowed at s, else the allowed mode of smallest index, else -1. */
static int swc_choose(uint64_t s, int keep)
{
    int p;
    if (swc_allowed(s, keep)) {
        return keep;
    }
    for (p = 0; p < SWC_MODES; p++) {
        if (swc_allowed(s, p)) {
            return p;
        }
    }
    return -1;
}

/* The flat index of lattice point k (each index within [lo, hi]): first axis fastest. */
static uint64_t swc_flat(const int64_t k[SWC_DIM])
{
    uint64_t flat = 0, stride = 1;
    int j;
    for (j = 0; j < SWC_DIM; j++) {
        uint64_t d = (uint64_t)(k[j] - swc_lo[j]);
        uint64_t term = d * stride;
        flat += term;
        stride *= swc_shape[j];
    }
    return flat;
}

static int swc_in_lattice(const int64_t k[SWC_DIM])
{
    int j;
    for (j = 0; j < SWC_DIM; j++) {
        if (k[j] < swc_lo[j] || k[j] > swc_hi[j]) {
            return 0;
        }
    }
    return 1;
}

/* out = phi[p] x + psi[p], summed as swc does: psi_i, then + phi_ij x_j for j = 0, 1, ... */
static void swc_flow(int p, const double x[SWC_DIM], double out[SWC_DIM])
{
    int i, j;
    for (i = 0; i < SWC_DIM; i++) {
        double acc = swc_psi[p][i];
        for (j = 0; j < SWC_DIM; j++) {
            double t = swc_phi[p][i][j] * x[j];
            acc = acc + t;
        }
        out[i] = acc;
    }
}

/* Squared Euclidean distance between x and the lattice point k, summed from the first axis. */
static double swc_dist2(const double x[SWC_DIM], const int64_t k[SWC_DIM])
{
    double sum = 0.0;
    int j;
    for (j = 0; j < SWC_DIM; j++) {
        double c = (double)k[j] * swc_h;
        double d = x[j] - c;
        double sq = d * d;
        sum = sum + sq;
    }
    return sum;
}

/* Every coordinate finite and within epsilon (plus a rounding margin) of the lattice's box. */
static int swc_near_domain(const double x[SWC_DIM])
{
    double margin = swc_measured_radius * (1.0 + 1e-6);
    int j;
    for (j = 0; j < SWC_DIM; j++) {
        double lo = (double)swc_lo[j] * swc_h;
        double hi = (double)swc_hi[j] * swc_h;
        if (!isfinite(x[j]) || !(x[j] >= lo - margin) || !(x[j] <= hi + margin)) {
            return 0;
        }
    }
    return 1;
}

/* ||x - k h|| <= epsilon + ||z|| (the measurement error; 0 without one), with swc's tolerance
   of 1e-9 relative. */
static int swc_tracking(const double x[SWC_DIM], const int64_t k[SWC_DIM])
{
#ifdef SWC_NO_TRACKING_CHECK
    (void)x;
    (void)k;
    return 1;
#else
    double eps = swc_measured_radius * (1.0 + 1e-9);
    return !(sqrt(swc_dist2(x, k)) > eps);
#endif
}

"#;

pub(super) const SOURCE_PLAIN: &str = r#"/* Without dwell time a symbolic state is a lattice point. */
static uint64_t swc_state_index(uint64_t q, int p, int i)
{
    (void)p;
    (void)i;
    return q;
}

/* The state struct holds only values its functions can produce. */
static int swc_valid(const struct swc_state *s)
{
    return s->initialized == SWC_MAGIC && swc_in_lattice(s->k) && s->mode >= 0 &&
           s->mode < SWC_MODES && s->counter == 0 && s->applied >= 0 &&
           s->applied < SWC_MODES && s->next_mode >= 0 && s->next_mode < SWC_MODES &&
           s->next_counter == 0 && (s->stepped == 0 || s->stepped == 1) &&
           (s->reached == 0 || s->reached == 1);
}

"#;

pub(super) const SOURCE_DWELL: &str = r#"/* With dwell time a symbolic state is (q, p, i), numbered (p*SWC_DWELL + i)*SWC_POINTS + q. */
static uint64_t swc_state_index(uint64_t q, int p, int i)
{
    uint64_t plane = (uint64_t)p * (uint64_t)SWC_DWELL + (uint64_t)i;
    return plane * (uint64_t)SWC_POINTS + q;
}

/* The state struct holds only values its functions can produce. */
static int swc_valid(const struct swc_state *s)
{
    return s->initialized == SWC_MAGIC && swc_in_lattice(s->k) && s->mode >= 0 &&
           s->mode < SWC_MODES && s->counter >= 0 && s->counter < SWC_DWELL &&
           s->applied >= 0 && s->applied < SWC_MODES && s->next_mode >= 0 &&
           s->next_mode < SWC_MODES && s->next_counter >= 0 && s->next_counter < SWC_DWELL &&
           (s->stepped == 0 || s->stepped == 1) && (s->reached == 0 || s->reached == 1);
}

"#;

pub(super) const SOURCE_SUCCESSOR: &str = r#"/* Step (1) of swc_step: the winning successor of (k, `flow`) with discrete part (`next`,
   `next_i`) nearest the measured x, as swc's closed loop picks it; for reach-avoid only the
   successors with fewer steps to the target than the current symbolic state `from`. The successors are the
   abstraction's: the lattice points c with ceil((y - eta)/h - 1e-9) <= c_j <= floor((y + eta)/h +
   1e-9) per axis (y = phi k h + psi) and ||y - c h||^2 <= eta^2. They are visited in odometer
   order (first axis fastest) and a later one replaces the best only if strictly nearer. The
   candidate box is clipped to the lattice, which only drops points swc rejects as well. */
static int swc_successor(const int64_t k[SWC_DIM], int flow, int next, int next_i, uint64_t from,
                         const double x[SWC_DIM], int64_t k_out[SWC_DIM])
{
    double qx[SWC_DIM], post[SWC_DIM];
    int64_t first[SWC_DIM], last[SWC_DIM], cand[SWC_DIM];
    double eta2 = swc_eta * swc_eta;
    double best = 0.0;
    int found = 0;
    int j;
    for (j = 0; j < SWC_DIM; j++) {
        qx[j] = (double)k[j] * swc_h;
    }
    swc_flow(flow, qx, post);
    for (j = 0; j < SWC_DIM; j++) {
        double a = ceil((post[j] - swc_eta) / swc_h - 1e-9);
        double b = floor((post[j] + swc_eta) / swc_h + 1e-9);
        double lo = (double)swc_lo[j];
        double hi = (double)swc_hi[j];
        if (!(a <= hi) || !(b >= lo)) {
            return SWC_ERR_STUCK;
        }
        if (a < lo) {
            a = lo;
        }
        if (b > hi) {
            b = hi;
        }
        if (!(a <= b)) {
            return SWC_ERR_STUCK;
        }
        first[j] = (int64_t)a;
        last[j] = (int64_t)b;
        cand[j] = first[j];
    }
    for (;;) {
        if (swc_dist2(post, cand) <= eta2) {
            uint64_t t = swc_state_index(swc_flat(cand), next, next_i);
            if (swc_progress(t, from) && swc_winning(t)) {
                double dx = swc_dist2(x, cand);
                if (!found || dx < best) {
                    found = 1;
                    best = dx;
                    for (j = 0; j < SWC_DIM; j++) {
                        k_out[j] = cand[j];
                    }
                }
            }
        }
        for (j = 0; j < SWC_DIM; j++) {
            if (cand[j] < last[j]) {
                cand[j]++;
                break;
            }
            cand[j] = first[j];
        }
        if (j == SWC_DIM) {
            break;
        }
    }
    return found ? SWC_OK : SWC_ERR_STUCK;
}

"#;

pub(super) const SOURCE_INIT: &str = r#"/* What every swc_step checks first: the arguments, the state, the domain (0: all hold). */
static int swc_step_checks(const struct swc_state *s, const double x[SWC_DIM])
{
    if (s == NULL || x == NULL) {
        return SWC_ERR_ARGUMENT;
    }
    if (!swc_valid(s)) {
        return SWC_ERR_STATE;
    }
    if (!swc_near_domain(x)) {
        return SWC_ERR_OUTSIDE_DOMAIN;
    }
    return 0;
}

/* The nearest lattice point (round halves away from zero, as swc), and the first mode whose
   initial symbolic state wins (or `mode` if >= 0). */
static int swc_start(struct swc_state *s, const double x0[SWC_DIM], int mode)
{
    int64_t k[SWC_DIM];
    uint64_t q;
    int j, p;
    if (s == NULL || x0 == NULL) {
        return SWC_ERR_ARGUMENT;
    }
    if (mode >= SWC_MODES) {
        return SWC_ERR_NO_SUCH_MODE;
    }
    for (j = 0; j < SWC_DIM; j++) {
        double r;
        if (!isfinite(x0[j])) {
            return SWC_ERR_OUTSIDE_DOMAIN;
        }
        r = round(x0[j] / swc_h);
        if (!(r >= (double)swc_lo[j]) || !(r <= (double)swc_hi[j])) {
            return SWC_ERR_OUTSIDE_DOMAIN;
        }
        k[j] = (int64_t)r;
    }
    q = swc_flat(k);
    if (mode >= 0) {
        if (!swc_winning(swc_state_index(q, mode, 0))) {
            return SWC_ERR_NOT_WINNING;
        }
        p = mode;
    } else {
        for (p = 0; p < SWC_MODES; p++) {
            if (swc_winning(swc_state_index(q, p, 0))) {
                break;
            }
        }
        if (p == SWC_MODES) {
            return SWC_ERR_NOT_WINNING;
        }
    }
    for (j = 0; j < SWC_DIM; j++) {
        s->k[j] = k[j];
    }
    s->mode = p;
    s->counter = 0;
    s->applied = p;
    s->next_mode = p;
    s->next_counter = 0;
    s->stepped = 0;
    s->reached = 0;
    s->initialized = SWC_MAGIC;
    return SWC_OK;
}

int swc_init(struct swc_state *s, const double x0[SWC_DIM])
{
    return swc_start(s, x0, -1);
}

int swc_init_mode(struct swc_state *s, const double x0[SWC_DIM], int mode)
{
    if (mode < 0) {
        return SWC_ERR_NO_SUCH_MODE;
    }
    return swc_start(s, x0, mode);
}

"#;

pub(super) const SOURCE_STEP_PLAIN: &str = r#"/* Without dwell time (swc's closed loop with `dwell` = None): the mode m chosen at q is applied
   during the period, and the next symbolic state is the winning successor of (q, m). */
int swc_step(struct swc_state *s, const double x[SWC_DIM], int *mode_out)
{
    int64_t k[SWC_DIM];
    int j, m;
    int err = swc_step_checks(s, x);
    if (err != 0) {
        return err;
    }
    for (j = 0; j < SWC_DIM; j++) {
        k[j] = s->k[j];
    }
    if (s->reached) {
        return SWC_REACHED;
    }
    /* (1) Advance the symbolic state of the previous period, now that x is known. */
    if (s->stepped) {
        uint64_t from = swc_state_index(swc_flat(s->k), 0, 0);
        int r = swc_successor(s->k, s->applied, s->next_mode, 0, from, x, k);
        if (r != SWC_OK) {
            return r;
        }
    }
    /* At the target the objective is met. */
    if (swc_at_target(swc_state_index(swc_flat(k), 0, 0))) {
        if (!swc_tracking(x, k)) {
            return SWC_ERR_TRACKING;
        }
        for (j = 0; j < SWC_DIM; j++) {
            s->k[j] = k[j];
        }
        s->stepped = 1;
        s->reached = 1;
        return SWC_REACHED;
    }
    /* (2) The lazy choice at the symbolic state: keep the current mode if allowed. */
    m = swc_choose(swc_state_index(swc_flat(k), 0, 0), s->mode);
    if (m < 0) {
        return SWC_ERR_STUCK;
    }
    if (!swc_tracking(x, k)) {
        return SWC_ERR_TRACKING;
    }
    /* (3) Remember and return it. */
    for (j = 0; j < SWC_DIM; j++) {
        s->k[j] = k[j];
    }
    s->mode = m;
    s->applied = m;
    s->next_mode = m;
    s->next_counter = 0;
    s->stepped = 1;
    if (mode_out != NULL) {
        *mode_out = m;
    }
    return m;
}
"#;

pub(super) const SOURCE_STEP_DWELL: &str = r#"/* With dwell time (swc's closed loop with `dwell` = N): at the symbolic state (q, p, i) the mode
   p is applied during the period, the lazy choice m (keep p if allowed) is the next symbolic
   state's mode, its counter is min(i + 1, N - 1) if m == p and 0 otherwise, and the next
   symbolic state is the winning (q', m, i') with q' a successor of (q, p). */
int swc_step(struct swc_state *s, const double x[SWC_DIM], int *mode_out)
{
    int64_t k[SWC_DIM];
    int j, p, i, m, next_i;
    int err = swc_step_checks(s, x);
    if (err != 0) {
        return err;
    }
    for (j = 0; j < SWC_DIM; j++) {
        k[j] = s->k[j];
    }
    p = s->mode;
    i = s->counter;
    if (s->reached) {
        return SWC_REACHED;
    }
    /* (1) Advance the symbolic state of the previous period, now that x is known. */
    if (s->stepped) {
        uint64_t from = swc_state_index(swc_flat(s->k), s->mode, s->counter);
        int r = swc_successor(s->k, s->applied, s->next_mode, s->next_counter, from, x, k);
        if (r != SWC_OK) {
            return r;
        }
        p = s->next_mode;
        i = s->next_counter;
    }
    /* At the target the objective is met. */
    if (swc_at_target(swc_state_index(swc_flat(k), p, i))) {
        if (!swc_tracking(x, k)) {
            return SWC_ERR_TRACKING;
        }
        for (j = 0; j < SWC_DIM; j++) {
            s->k[j] = k[j];
        }
        s->mode = p;
        s->counter = i;
        s->stepped = 1;
        s->reached = 1;
        return SWC_REACHED;
    }
    /* (2) The lazy choice at (q, p, i): the next symbolic state's mode. */
    m = swc_choose(swc_state_index(swc_flat(k), p, i), p);
    if (m < 0) {
        return SWC_ERR_STUCK;
    }
    if (!swc_tracking(x, k)) {
        return SWC_ERR_TRACKING;
    }
    if (m == p) {
        next_i = i + 1 < SWC_DWELL - 1 ? i + 1 : SWC_DWELL - 1;
    } else {
        next_i = 0;
    }
    /* (3) Remember it; the mode applied now is the symbolic state's. */
    for (j = 0; j < SWC_DIM; j++) {
        s->k[j] = k[j];
    }
    s->mode = p;
    s->counter = i;
    s->applied = p;
    s->next_mode = m;
    s->next_counter = next_i;
    s->stepped = 1;
    if (mode_out != NULL) {
        *mode_out = p;
    }
    return p;
}
"#;

pub(super) const SOURCE_PROGRESS_SAFETY: &str = r#"/* A safety controller: every winning successor will do, and there is no target. */
static int swc_progress(uint64_t t, uint64_t from)
{
    (void)t;
    (void)from;
    return 1;
}

static int swc_at_target(uint64_t s)
{
    (void)s;
    return 0;
}

"#;

pub(super) const SOURCE_PROGRESS_REACH: &str = r#"/* Reach-avoid: a successor t of the symbolic state `from` makes progress iff it has fewer steps
   to the target (a losing t has the largest value of the type and never does). */
static int swc_progress(uint64_t t, uint64_t from)
{
    return swc_steps[t] < swc_steps[from];
}

static int swc_at_target(uint64_t s)
{
    return swc_steps[s] == 0;
}

"#;

pub(super) const SOURCE_PROGRESS_STAY: &str = r#"/* Reach-and-stay: a successor t of `from` makes progress iff it has fewer steps to the target's
   invariant part, or, once there (0 steps), stays in it (a losing t has the largest value of the
   type and never does). The objective is never over: swc_step never returns SWC_REACHED. */
static int swc_progress(uint64_t t, uint64_t from)
{
    return swc_steps[from] == 0 ? swc_steps[t] == 0 : swc_steps[t] < swc_steps[from];
}

static int swc_at_target(uint64_t s)
{
    (void)s;
    return 0;
}

"#;

pub(super) const SOURCE_PROGRESS_RECUR: &str = r#"/* Recurrence: a successor t of `from` makes progress iff it has fewer steps to the next visit
   of the target, or, at a visit (0 steps), is winning (checked beside this). The objective is
   never over: swc_step never returns SWC_REACHED. */
static int swc_progress(uint64_t t, uint64_t from)
{
    return swc_steps[from] == 0 || swc_steps[t] < swc_steps[from];
}

static int swc_at_target(uint64_t s)
{
    (void)s;
    return 0;
}

"#;
