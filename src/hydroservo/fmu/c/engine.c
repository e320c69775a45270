/* The engine's update, in C: a port of hydroservo.sim.kernel.run_steps for one step at a
 * time (the exact transition of each mode over the update interval, the guards' crossings
 * located on the Taylor polynomial of the sub-step; with the nonlinear plant its RK4 path;
 * the FEEL update, and FEEL2's of hydroservo.sim.faults), reading the engine's own model
 * arrays, which the exporter writes into model_data.h.
 *
 * The sums are the kernel's, term for term and in the same order (docs/engine.md): the
 * transition matvec row by row from +0.0, the guard and force rows over their non-zero
 * terms. Compiled without floating-point contraction (-ffp-contract=off) and without
 * -ffast-math, as numba compiles the kernel, so a run is the engine's to round-off. */

#include "engine.h"

#include <math.h>
#include <string.h>

#include "feel.h"
#include "model_data.h"
#include "physics.h"

#define DIVERGED 1e12

static void matvec(const double E[NZ][NZ], const double *z, double *out)
{
    for (int r = 0; r < NZ; r++) {
        double acc = 0.0;
        for (int c = 0; c < NZ; c++)
            acc += E[r][c] * z[c];
        out[r] = acc;
    }
}

static double row_dot(const uint64_t *code, const double *coef, uint64_t *p, const double *z)
{
    uint64_t end = *p + 1 + code[*p];
    uint64_t q = *p + 1;
    double acc = 0.0;
    while (q < end) {
        acc += coef[q] * z[code[q]];
        q++;
    }
    *p = q;
    return acc;
}

/* kernel._guard_rows: value, slope and scale of mode m's guards at z. */
static void guard_rows(int m, const double *z, double *g, double *dg, double *scale)
{
    uint64_t p = G_CODE[m];
    for (int k = 0; k < N_G[m]; k++) {
        double a = 0.0, s = 0.0;
        uint64_t end = p + 1 + G_CODE[p];
        p++;
        while (p < end) {
            double t = G_COEF[p] * z[G_CODE[p]];
            a += t;
            s += fabs(t);
            p++;
        }
        double d = row_dot(G_CODE, G_COEF, &p, z);
        g[k] = a;
        dg[k] = d;
        scale[k] = s;
    }
}

static double poly_eval(const double *coef, int n, double tau)
{
    double acc = 0.0;
    for (int k = n - 1; k >= 0; k--)
        acc = acc * tau + coef[k];
    return acc;
}

static int armed(double g0, double dg0, double scale)
{
    double tol = 1e-12 * scale;
    return g0 < -tol || (g0 <= tol && dg0 < 0.0);
}

static double hermite_peak(double g0, double dg0, double g1, double dg1, double h)
{
    double best = fmax(g0, g1);
    for (int k = 1; k < 16; k++) {
        double t = k / 16.0;
        double t2 = t * t, t3 = t * t2; /* exact: t has four significant bits */
        double h00 = 2 * t3 - 3 * t2 + 1;
        double h10 = t3 - 2 * t2 + t;
        double h01 = -2 * t3 + 3 * t2;
        double h11 = t3 - t2;
        double v = h00 * g0 + h10 * h * dg0 + h01 * g1 + h11 * h * dg1;
        best = fmax(best, v);
    }
    return best;
}

static int crossing(double g0, double g1, double dg0, double dg1, double scale, double h)
{
    if (g1 < 0.0 && (dg0 <= 0.0 || dg1 >= 0.0))
        return 0;
    if (!armed(g0, dg0, fmax(scale, 1e-300)))
        return 0;
    if (g1 >= 0.0)
        return 1;
    return hermite_peak(g0, dg0, g1, dg1, h) >= 0.0;
}

static int guard_fires(int m, int k, const double *z0, const double *z1, double h)
{
    double g0 = 0.0, g1 = 0.0, dg0 = 0.0, dg1 = 0.0, scale = 0.0;
    for (int c = 0; c < NZ; c++) {
        double a = G[m][k][c], b = GM[m][k][c];
        g0 += a * z0[c];
        g1 += a * z1[c];
        dg0 += b * z0[c];
        dg1 += b * z1[c];
        scale += fabs(a * z0[c]);
    }
    return crossing(g0, g1, dg0, dg1, scale, h);
}

static void taylor_terms(int m, const double *z, double W[TAYLOR_TERMS][NZ])
{
    for (int c = 0; c < NZ; c++)
        W[0][c] = z[c] / SCALE[m][c];
    for (int k = 1; k < TAYLOR_TERMS; k++)
        for (int r = 0; r < NZ; r++) {
            double acc = 0.0;
            for (int c = 0; c < NZ; c++)
                acc += MB[m][r][c] * W[k - 1][c];
            W[k][r] = acc / k;
        }
}

static void taylor_eval(int m, double W[TAYLOR_TERMS][NZ], double tau, double *out)
{
    for (int c = 0; c < NZ; c++) {
        double acc = 0.0;
        for (int k = TAYLOR_TERMS - 1; k >= 0; k--)
            acc = acc * tau + W[k][c];
        out[c] = acc * SCALE[m][c];
    }
}

static double first_root(const double *coef, int n_coef, double length, double scale)
{
    const int n = 64;
    double t_prev = 0.0;
    double v_prev = poly_eval(coef, n_coef, 0.0);
    int seen_negative = v_prev < 0.0 || (v_prev <= 1e-12 * scale);
    for (int k = 1; k <= n; k++) {
        double t = length * k / n;
        double v = poly_eval(coef, n_coef, t);
        if (v < 0.0) {
            seen_negative = 1;
        } else if (seen_negative) {
            double lo = t_prev, hi = t;
            for (int i = 0; i < 80; i++) {
                double mid = 0.5 * (lo + hi);
                if (poly_eval(coef, n_coef, mid) >= 0.0)
                    hi = mid;
                else
                    lo = mid;
                if (hi - lo <= 1e-16 * fmax(length, 1e-300))
                    break;
            }
            return hi;
        }
        t_prev = t;
        v_prev = v;
    }
    return -1.0;
}

static int do_switch(double *z, int mode, int j)
{
    int ci = G_CLAMP[mode][j];
    if (ci >= 0)
        z[ci] = G_VALUE[mode][j];
    return G_TARGET[mode][j];
}

/* kernel._advance_linear */
static int advance_linear(double *z, int mode, int fires)
{
    double z1[NZ], zt[NZ], coef[TAYLOR_TERMS];
    double W[TAYLOR_TERMS][NZ];
    const double hsub = H_STEP / N_SUB;
    if (!fires) {
        matvec(E_STEP[mode], z, z1);
        int fired = 0;
        for (int k = 0; k < N_G[mode]; k++)
            if (guard_fires(mode, k, z, z1, hsub * N_SUB)) {
                fired = 1;
                break;
            }
        if (!fired) {
            memcpy(z, z1, sizeof z1);
            return mode;
        }
    }
    for (int s = 0; s < N_SUB; s++) {
        double remaining = hsub;
        int full = 1;
        while (remaining > 0.0) {
            if (full) {
                matvec(E_SUB[mode], z, z1);
            } else {
                taylor_terms(mode, z, W);
                taylor_eval(mode, W, remaining, z1);
            }
            double best_t = 2.0 * remaining;
            int best_j = -1, first = 1;
            for (int k = 0; k < N_G[mode]; k++) {
                if (!guard_fires(mode, k, z, z1, remaining))
                    continue;
                if (first) {
                    taylor_terms(mode, z, W);
                    first = 0;
                }
                double scale = 0.0;
                for (int c = 0; c < NZ; c++)
                    scale += fabs(G[mode][k][c] * z[c]);
                for (int q = 0; q < TAYLOR_TERMS; q++) {
                    double acc = 0.0;
                    for (int c = 0; c < NZ; c++)
                        acc += (G[mode][k][c] * SCALE[mode][c]) * W[q][c];
                    coef[q] = acc;
                }
                double t = first_root(coef, TAYLOR_TERMS, remaining, fmax(scale, 1e-300));
                if (t >= 0.0 && t < best_t) {
                    best_t = t;
                    best_j = k;
                }
            }
            if (best_j < 0) {
                memcpy(z, z1, sizeof z1);
                break;
            }
            taylor_eval(mode, W, best_t, zt);
            memcpy(z, zt, sizeof zt);
            mode = do_switch(z, mode, best_j);
            remaining -= best_t;
            full = 0;
            if (remaining <= 1e-14 * hsub)
                break;
        }
    }
    return mode;
}

#if PHYSICS
/* kernel._rhs: z' = M z plus the nonlinear plant (no force law: the FMU exports none). */
static void rhs(int mode, const double *z, double *out)
{
    matvec(M_[mode], z, out);
    physics_rhs(z, PHYS_IDX, PHYS_PAR, N_PHYS_PAR, NZ, out);
}

static void rk4(int mode, const double *z, double h, double *out, double *k1, double *k2,
                double *k3, double *k4, double *tmp)
{
    rhs(mode, z, k1);
    for (int c = 0; c < NZ; c++)
        tmp[c] = z[c] + 0.5 * h * k1[c];
    rhs(mode, tmp, k2);
    for (int c = 0; c < NZ; c++)
        tmp[c] = z[c] + 0.5 * h * k2[c];
    rhs(mode, tmp, k3);
    for (int c = 0; c < NZ; c++)
        tmp[c] = z[c] + h * k3[c];
    rhs(mode, tmp, k4);
    for (int c = 0; c < NZ; c++)
        out[c] = z[c] + h / 6.0 * (k1[c] + 2 * k2[c] + 2 * k3[c] + k4[c]);
}

static double dot(const double *a, const double *b)
{
    double acc = 0.0;
    for (int c = 0; c < NZ; c++)
        acc += a[c] * b[c];
    return acc;
}

/* kernel._guard_fires with the slopes from the right-hand side's values (RK4's path). */
static int guard_fires_rhs(int m, int k, const double *z0, const double *z1, const double *s0,
                           const double *s1, double h)
{
    double g0 = 0.0, g1 = 0.0, dg0 = 0.0, dg1 = 0.0, scale = 0.0;
    for (int c = 0; c < NZ; c++) {
        double a = G[m][k][c];
        g0 += a * z0[c];
        g1 += a * z1[c];
        dg0 += a * s0[c];
        dg1 += a * s1[c];
        scale += fabs(a * z0[c]);
    }
    return crossing(g0, g1, dg0, dg1, scale, h);
}

/* kernel._advance_rk4: fixed-step RK4, guards by Hermite. */
static int advance_rk4(double *z, int mode, double h, long n_rk)
{
    double z1[NZ], dz0[NZ], dz1[NZ], k1[NZ], k2[NZ], k3[NZ], k4[NZ], tmp[NZ], tmp2[NZ];
    double hs = h / n_rk;
    for (long s = 0; s < n_rk; s++) {
        double remaining = hs;
        while (remaining > 0.0) {
            rk4(mode, z, remaining, z1, k1, k2, k3, k4, tmp);
            rhs(mode, z, dz0);
            rhs(mode, z1, dz1);
            double best_t = 2.0 * remaining;
            int best_j = -1;
            for (int k = 0; k < N_G[mode]; k++) {
                if (!guard_fires_rhs(mode, k, z, z1, dz0, dz1, remaining))
                    continue;
                double g0 = dot(G[mode][k], z), g1 = dot(G[mode][k], z1);
                double d0 = dot(G[mode][k], dz0) * remaining;
                double d1 = dot(G[mode][k], dz1) * remaining;
                double coef[4] = {g0, d0, -3 * g0 - 2 * d0 + 3 * g1 - d1,
                                  2 * g0 + d0 - 2 * g1 + d1};
                double t = first_root(coef, 4, 1.0, fabs(g0) + fabs(g1) + 1e-300);
                if (t >= 0.0 && t * remaining < best_t) {
                    best_t = t * remaining;
                    best_j = k;
                }
            }
            if (best_j < 0) {
                memcpy(z, z1, sizeof z1);
                break;
            }
            rk4(mode, z, best_t, tmp, k1, k2, k3, k4, tmp2);
            memcpy(z, tmp, sizeof tmp);
            mode = do_switch(z, mode, best_j);
            remaining -= best_t;
            if (remaining <= 1e-14 * hs)
                break;
        }
    }
    return mode;
}
#endif

/* kernel.settle_mode: after a jump of an input, every guard already positive fires. */
static int settle_mode(double *z, int mode)
{
    for (int i = 0; i < 8; i++) {
        int moved = 0;
        for (int k = 0; k < N_G[mode]; k++) {
            double g = 0.0, scale = 0.0;
            for (int c = 0; c < NZ; c++) {
                g += G[mode][k][c] * z[c];
                scale += fabs(G[mode][k][c] * z[c]);
            }
            if (g > 1e-12 * scale) {
                mode = do_switch(z, mode, k);
                moved = 1;
                break;
            }
        }
        if (!moved)
            break;
    }
    return mode;
}

/* kernel._settle_known */
static int settle_known(double *z, int mode, double *g, double *dg, double *scale)
{
    for (int i = 0; i < 8; i++) {
        int moved = 0;
        for (int k = 0; k < N_G[mode]; k++)
            if (g[k] > 1e-12 * scale[k]) {
                mode = do_switch(z, mode, k);
                guard_rows(mode, z, g, dg, scale);
                moved = 1;
                break;
            }
        if (!moved)
            break;
    }
    return mode;
}

/* simulate.initial_mode: contact from the gap, the limits from the pressure and the current
 * command (a pressure beyond its limit is clamped in z). */
int engine_initial_mode(double *z)
{
    int contact = z[IX_TH] - z[IX_THB] > 0 ? 1 : 0;
    int pressure = 0, current = 0;
    if (HAS_PRESSURE_LIMIT && fabs(z[IX_DP]) >= PRESSURE_LIMIT) {
        pressure = z[IX_DP] > 0 ? 1 : -1;
        z[IX_DP] = pressure * PRESSURE_LIMIT;
    }
    if (HAS_CURRENT_LIMIT) {
        double i_cmd = 0.0;
        for (int c = 0; c < NZ; c++)
            i_cmd += I_CMD_ROWS[contact][c] * z[c];
        if (fabs(i_cmd) > CURRENT_LIMIT)
            current = i_cmd > 0 ? 1 : -1;
    }
    return MODE_INDEX[contact][pressure + 1][current + 1];
}

void engine_start(engine_state *st)
{
    st->mode = engine_initial_mode(st->z);
    st->known = 0;
    st->finite = 0;
    st->g0 = st->gbuf[0];
    st->dg0 = st->gbuf[1];
    st->s0 = st->gbuf[2];
    st->g1 = st->gbuf[3];
    st->dg1 = st->gbuf[4];
    st->s1 = st->gbuf[5];
    st->pending = 0.0;
    st->k = 0;
    st->adc = 0;
    if (CONTROLLER != CONTROLLER_NONE)
        feel_start(st->mem, st->io);
    safety_initial(st->safety);
    st->last_count = 0;
    st->dumped = 0;
}

void engine_input(engine_state *st, int index, double value)
{
    st->z[index] = value;
    st->jumped = 1;
}

/* The mode after the controller wrote z (kernel._settle_written), the carried guards kept. */
static void settle_written(engine_state *st)
{
    if (PHYSICS) {
        st->mode = settle_mode(st->z, st->mode);
        return;
    }
    if (!st->known) {
        guard_rows(st->mode, st->z, st->g0, st->dg0, st->s0);
        st->known = 1;
    }
    for (int j = 0; j < N_G[st->mode]; j++)
        if (st->g0[j] > 1e-12 * st->s0[j]) {
            st->mode = settle_known(st->z, st->mode, st->g0, st->dg0, st->s0);
            return;
        }
}

/* sim.faults' fault codes (FAULTS' order). */
enum { F_NONE, F_STALL, F_DROP, F_AD_STUCK, F_AD_ZERO, F_AD_FULL, F_WIRE, F_NOISE,
       F_DA_STUCK, F_VALVE_OPEN, F_SUPPLY, F_BARRIER };

/* sim.faults.feel2_engine_update: the force through FEEL's A/D (the dense force row, as
 * that update sums it), the position and tachometer A/Ds, one FEEL2 cycle unless the fault
 * stops it, the safety layer, the D/A's input written; the fault applied (but the noise
 * burst, whose draws are numpy's: refused by the FMU). */
static void feel2_update(engine_state *st, const feel_settings *fs)
{
    double *z = st->z;
    long k = st->k;
    int64_t code = fs->fault;
    int active = code != F_NONE && k >= fs->fault_step;
    int jumped = 0;
    if (active && code == F_BARRIER && k == fs->fault_step) {
        z[IX_THB] = NO_BARRIER_RAD;
        jumped = 1;
    }
    double force = 0.0;
    for (int c = 0; c < NZ; c++)
        force += F_ROWS[st->mode][c] * z[c];
    force = force + (fs->hum_lb * sin(2.0 * 3.141592653589793 * fs->hum_hz * (k * H_STEP))
                     + 0.0);
    double x = force / fs->lb_per_count + fs->adc_offset_counts + 0.5;
    int finite = x == x;
    int64_t count = feel_adc_count(force, fs->lb_per_count, fs->adc_offset_counts, fs->adc_bits);
    if (active && code == F_AD_STUCK)
        count = st->last_count;
    else if (active && code == F_AD_ZERO)
        count = 0;
    else if (active && code == F_AD_FULL)
        count = ((int64_t)1 << (fs->adc_bits - 1)) - 1;
    else if (active && code == F_WIRE) {
        count = 0;
        finite = 0;
    }
    st->last_count = count;
    st->adc = count;
    int64_t adrb = feel_adrb_word(count, fs->read_shift);
    int ran = 1;
    if (active && code == F_STALL)
        ran = 0;
    else if (active && code == F_DROP && (k - fs->fault_step) % fs->fault_every == 0)
        ran = 0;
    if (ran) {
        int64_t pos_w = 0, tach_w = 0;
        if (FEEL2_LOOPS) {
            pos_w = feel_adrb_word(feel_adc_count(z[IX_TH], fs->rad_per_count / 4.0, 0.0, 12),
                                   6);
            tach_w = feel_adrb_word(feel_adc_count(z[IX_THDOT], fs->tach_rad_s_per_count, 0.0,
                                                   12), 6);
        }
        feel2_cycle(st->mem, st->ext, st->io, adrb, pos_w, tach_w, fs->switches,
                    fs->force_shift, fs->read_shift, fs->shftp);
        if (FEEL2_LOOPS) /* UPCOM - POS, tad of the negated word */
            safety_motion_check(st->safety, fs->cfg,
                                (st->mem[FEEL_UPCOM] + ((st->ext[FEEL2_POS] ^ 0777777) + 1)
                                 % 01000000) % 01000000, st->ext[FEEL2_TACH]);
    }
    int64_t word, valve_on;
    safety_update(st->safety, fs->cfg, ran, adrb, finite, st->io[FEEL_IO_DA2], &word, &valve_on);
    if (st->safety[S_CATEGORY] >= 0 && st->safety[S_CATEGORY] != STOP_0)
        st->mem[FEEL_LIMITR] = 0; /* the program's controlled stop: the command held */
    double value;
    if (FEEL2_LOOPS)
        value = feel_da_count(st->io[FEEL2_IO_DA5]) * fs->valve_mA_per_count;
    else
        value = feel_da_count(word) * fs->rad_per_count;
    if (active && code == F_DA_STUCK)
        value = z[IX_THC];
    if (FEEL2_LOOPS) {
        if (active && code == F_VALVE_OPEN)
            value = 511 * fs->valve_mA_per_count;
        if ((active && code == F_SUPPLY) || valve_on == 0) {
            if (st->dumped == 0) {
                z[IX_XS] = 0.0;
                z[IX_XS_DOT] = 0.0;
                st->dumped = 1;
                jumped = 1;
            }
            if (valve_on == 0 && st->dumped == 1) {
                z[IX_DP] = 0.0;
                st->dumped = 2;
                jumped = 1;
            }
            value = 0.0;
        }
    }
    z[IX_THC] = value;
    st->finite = 0;
    if (jumped || THC_READ)
        st->known = 0;
    settle_written(st);
}

/* The update at step k: the inputs' jumps settled, then the controller (run_steps' loop
 * body before its record). */
void engine_update(engine_state *st, const feel_settings *fs)
{
    if (st->jumped) {
        st->jumped = 0;
        st->known = 0;
        st->finite = 0;
        st->mode = settle_mode(st->z, st->mode);
    }
    if (CONTROLLER == CONTROLLER_NONE)
        return;
    if (CONTROLLER == CONTROLLER_FEEL2) {
        feel2_update(st, fs);
        return;
    }
    uint64_t p = F_CODE[st->mode];
    double force_lb = row_dot(F_CODE, F_COEF, &p, st->z);
    double force;
    if (fs->hum_lb == 0.0)
        force = force_lb + 0.0; /* no noise in the FMU: the engine adds noise_lb = 0 */
    else
        force = force_lb + (fs->hum_lb * sin(2.0 * 3.141592653589793 * fs->hum_hz * (st->k * H_STEP)) + 0.0);
    int64_t count = feel_adc_count(force, fs->lb_per_count, fs->adc_offset_counts, fs->adc_bits);
    st->adc = count;
    int64_t adrb = feel_adrb_word(count, fs->read_shift);
    feel_cycle(st->mem, st->io, adrb, fs->switches, fs->force_shift, fs->read_shift, fs->shftp);
    double value = feel_da_count(st->io[FEEL_IO_DA2]) * fs->rad_per_count;
    double written;
    if (fs->delay) {
        written = st->pending;
        st->pending = value;
    } else {
        written = value;
    }
    st->z[IX_THC] = written;
    if (PHYSICS) {
        st->mode = settle_mode(st->z, st->mode);
        return;
    }
    if (THC_READ)
        st->known = 0;
    if (!st->known) {
        guard_rows(st->mode, st->z, st->g0, st->dg0, st->s0);
        st->known = 1;
    }
    int inside = 1;
    for (int j = 0; j < N_G[st->mode]; j++)
        if (st->g0[j] > 1e-12 * st->s0[j])
            inside = 0;
    if (!inside)
        st->mode = settle_known(st->z, st->mode, st->g0, st->dg0, st->s0);
}

/* One held-input step of the exact transition (run_steps' linear branch and divergence
 * test). Returns 0, or 1 when a state passed 1e12 (the loop diverged). */
int engine_advance(engine_state *st)
{
#if PHYSICS
    long n_here = physics_substeps(st->z, PHYS_IDX, PHYS_PAR, H_STEP, RK4_RATE_STEP);
    if (n_here < N_RK)
        n_here = N_RK;
    st->mode = advance_rk4(st->z, st->mode, H_STEP, n_here);
    st->k += 1;
    if (physics_violation(st->z, PHYS_IDX, PHYS_PAR))
        return 2;
    for (int c = 0; c < NZ; c++)
        if (!(fabs(st->z[c]) < DIVERGED))
            return 1;
    st->finite = 1;
    return 0;
#else
    double *z = st->z;
    double z1[NZ];
    const double h_step = H_STEP / N_SUB * N_SUB;
    int mode = st->mode;
    if (!st->known)
        guard_rows(mode, z, st->g0, st->dg0, st->s0);
    matvec(E_STEP[mode], z, z1);
    int n = N_G[mode];
    guard_rows(mode, z1, st->g1, st->dg1, st->s1);
    int fired = 0;
    for (int j = 0; j < n; j++)
        if (crossing(st->g0[j], st->g1[j], st->dg0[j], st->dg1[j], st->s0[j], h_step)) {
            fired = 1;
            break;
        }
    if (fired) {
        st->mode = advance_linear(z, mode, st->finite);
        st->known = 0;
    } else {
        double *t;
        memcpy(z, z1, sizeof z1);
        t = st->g0; st->g0 = st->g1; st->g1 = t;
        t = st->dg0; st->dg0 = st->dg1; st->dg1 = t;
        t = st->s0; st->s0 = st->s1; st->s1 = t;
        st->known = 1;
    }
    st->k += 1;
    for (int c = 0; c < NZ; c++)
        if (!(fabs(z[c]) < DIVERGED))
            return 1;
    st->finite = 1;
    return 0;
#endif
}

/* A copy of the state (the guards' carried values by their buffers). */
void engine_copy(engine_state *to, const engine_state *from)
{
    memcpy(to, from, sizeof *to);
    to->g0 = to->gbuf[0] + (from->g0 - from->gbuf[0]);
    to->dg0 = to->gbuf[0] + (from->dg0 - from->gbuf[0]);
    to->s0 = to->gbuf[0] + (from->s0 - from->gbuf[0]);
    to->g1 = to->gbuf[0] + (from->g1 - from->gbuf[0]);
    to->dg1 = to->gbuf[0] + (from->dg1 - from->gbuf[0]);
    to->s1 = to->gbuf[0] + (from->s1 - from->gbuf[0]);
}

/* Output row r (the model's C rows, per mode) at the state. */
double engine_output(const engine_state *st, int r)
{
    const double *z = st->z;
#if PHYSICS
    double shown[NZ]; /* the records' view: the chambers at their floored pressures */
    if (physics_state(st->z, PHYS_IDX, PHYS_PAR, NZ, shown))
        z = shown;
#endif
    double acc = 0.0;
    for (int c = 0; c < NZ; c++)
        acc += OUT_ROWS[st->mode][r][c] * z[c];
    return acc;
}
