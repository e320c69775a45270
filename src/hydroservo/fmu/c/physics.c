/* The nonlinear servo plant (orifices, chambers, leakage, friction, stops, backlash): a C
 * port of hydroservo.sim.servo and the closed forms it compiles from
 * hydroservo.model.physics (mixture_bulk_modulus, vapour_floor), written once, operation
 * for operation; docs/nonlinear.md has the equations. Python's min and max are spelt out
 * (they keep the first of equal arguments). */

#include "physics.h"

#include <math.h>

#define ATMOSPHERE_PSI 14.696

enum {
    P_PS, P_PR, P_BETA, P_V0, P_D, P_K, P_GI, P_GE, P_TC, P_TS, P_WS, P_BV, P_WSTICK, P_STOP,
    P_KSTOP, P_BSTOP, P_RELIEF, P_RSLOPE, P_XSMAX, P_PLAM, P_I, P_AIR, P_NAIR, P_PVAP,
    P_VBAND, P_OVERRUN, P_BACKLASH, P_KSEAL, P_BSEAL, P_IVANE, P_IBAR, P_NFIXED
};

static double pmax(double a, double b) { return b > a ? b : a; }
static double pmin(double a, double b) { return b < a ? b : a; }

static double modulus(double p_abs, double beta, double air, double n)
{
    if (air == 0.0)
        return beta;
    double ratio = ATMOSPHERE_PSI / p_abs;
    double gas = air * (n == 1.0 ? ratio : pow(ratio, 1.0 / n));
    return beta * (1.0 + gas) / (1.0 + gas * beta / (n * p_abs));
}

static double vapour_floor(double p, double p_vapour, double band)
{
    double top = p_vapour + band;
    double x = p + ATMOSPHERE_PSI;
    if (x >= top)
        return p;
    return p_vapour + band * exp((x - top) / band) - ATMOSPHERE_PSI;
}

static double signed_root(double dp, double p_laminar)
{
    double a = fabs(dp);
    if (a >= p_laminar) {
        double r = sqrt(a);
        return dp >= 0.0 ? r : -r;
    }
    double x = dp / p_laminar;
    return sqrt(p_laminar) * x * (1.25 - 0.25 * x * x);
}

static void chamber_pressures(const double *z, const long *idx, const double *par, double *p1,
                              double *p2)
{
    double mid = 0.5 * (par[P_PS] + par[P_PR]) + z[idx[4]];
    double half = 0.5 * z[idx[2]];
    *p1 = mid + half;
    *p2 = mid - half;
}

static void chamber_rates(const double *par, double th, double w, double xs_state, double p1,
                          double p2, double *dp1, double *dp2)
{
    double xs = pmin(pmax(xs_state, -par[P_XSMAX]), par[P_XSMAX]);
    double ps = par[P_PS], pr = par[P_PR], lam = par[P_PLAM];
    double k = par[P_K];
    double q1, q2;
    if (xs >= 0.0) {
        q1 = k * xs * signed_root(ps - p1, lam);
        q2 = k * xs * signed_root(p2 - pr, lam);
    } else {
        q1 = k * xs * signed_root(p1 - pr, lam);
        q2 = k * xs * signed_root(ps - p2, lam);
    }
    double dp = p1 - p2;
    double q_int = par[P_GI] * dp;
    double relief = par[P_RELIEF];
    if (dp > relief)
        q_int += par[P_RSLOPE] * (dp - relief);
    else if (dp < -relief)
        q_int += par[P_RSLOPE] * (dp + relief);
    double d = par[P_D];
    double v1 = par[P_V0] + d * th;
    double v2 = par[P_V0] - d * th;
    double beta = par[P_BETA], air = par[P_AIR], n = par[P_NAIR];
    double beta1 = modulus(p1 + ATMOSPHERE_PSI, beta, air, n);
    double beta2 = modulus(p2 + ATMOSPHERE_PSI, beta, air, n);
    *dp1 = beta1 / v1 * (q1 - d * w - q_int - par[P_GE] * (p1 - pr));
    *dp2 = beta2 / v2 * (-q2 + d * w + q_int - par[P_GE] * (p2 - pr));
}

static double stop_torque(double th, double w, const double *par)
{
    double stop = par[P_STOP];
    double on_stop = 0.0;
    if (th > stop)
        on_stop = pmax(0.0, par[P_KSTOP] * (th - stop) + par[P_BSTOP] * w);
    else if (th < -stop)
        on_stop = pmin(0.0, par[P_KSTOP] * (th + stop) + par[P_BSTOP] * w);
    return on_stop;
}

static double friction_torque(double w, double applied, const double *par)
{
    double ts = par[P_TS];
    double band = par[P_WSTICK];
    if (fabs(w) < band)
        return pmin(pmax(applied + ts / band * w, -ts), ts);
    double ratio = w / par[P_WS];
    double level = par[P_TC] + (ts - par[P_TC]) * exp(-ratio * ratio);
    return w > 0.0 ? level : -level;
}

static double vane_rates(const double *z, const long *idx, const double *par, double *out,
                         double th, double w, double drive, double p1, double p2)
{
    double dp1, dp2;
    chamber_rates(par, th, w, z[idx[3]], p1, p2, &dp1, &dp2);
    out[idx[2]] += dp1 - dp2;
    out[idx[4]] += 0.5 * (dp1 + dp2);
    double on_stop = stop_torque(th, w, par);
    double torque = on_stop + par[P_BV] * w;
    if (par[P_TS] > 0.0)
        torque += friction_torque(w, drive - on_stop, par);
    return torque;
}

static double coupling_torque(const double *z, const long *idx, const double *par)
{
    double half = 0.5 * par[P_BACKLASH];
    double gap = z[idx[5]] - z[idx[0]];
    double rel = z[idx[6]] - z[idx[1]];
    if (gap > half)
        return pmax(0.0, par[P_KSEAL] * (gap - half) + par[P_BSEAL] * rel);
    if (gap < -half)
        return pmin(0.0, par[P_KSEAL] * (gap + half) + par[P_BSEAL] * rel);
    return 0.0;
}

void physics_rhs(const double *z, const long *idx, const double *par, long n_par, int nz,
                 double *out)
{
    double p1s, p2s;
    chamber_pressures(z, idx, par, &p1s, &p2s);
    double p1 = vapour_floor(p1s, par[P_PVAP], par[P_VBAND]);
    double p2 = vapour_floor(p2s, par[P_PVAP], par[P_VBAND]);
    double dP = z[idx[2]];
    if (p1 != p1s || p2 != p2s) {
        double excess = (p1 - p1s) - (p2 - p2s);
        dP += excess;
        if (n_par > P_NFIXED)
            for (int r = 0; r < nz; r++) {
                double c = par[P_NFIXED + r];
                if (c != 0.0)
                    out[r] += c * excess;
            }
    }
    if (par[P_BACKLASH] > 0.0) {
        double w = z[idx[6]];
        double coupling = coupling_torque(z, idx, par);
        out[idx[1]] = (par[P_I] * out[idx[1]] + coupling) / par[P_IBAR];
        double drive = par[P_D] * dP - coupling;
        double torque = vane_rates(z, idx, par, out, z[idx[5]], w, drive, p1, p2);
        out[idx[5]] += w;
        out[idx[6]] += (drive - torque) / par[P_IVANE];
        return;
    }
    double w = z[idx[1]];
    double torque = vane_rates(z, idx, par, out, z[idx[0]], w, par[P_I] * out[idx[1]], p1, p2);
    out[idx[1]] -= torque / par[P_I];
}

static double root_slope(double dp, double p_laminar)
{
    if (dp >= p_laminar)
        return 0.5 / sqrt(dp);
    double x = dp / p_laminar;
    return (1.25 - 0.75 * x * x) / sqrt(p_laminar);
}

double physics_rate(const double *z, const long *idx, const double *par)
{
    double xs = pmin(fabs(z[idx[3]]), par[P_XSMAX]);
    double p1s, p2s;
    chamber_pressures(z, idx, par, &p1s, &p2s);
    double p1 = vapour_floor(p1s, par[P_PVAP], par[P_VBAND]);
    double p2 = vapour_floor(p2s, par[P_PVAP], par[P_VBAND]);
    double ps = par[P_PS], pr = par[P_PR], lam = par[P_PLAM];
    double drop = pmin(pmin(ps - p1, p2 - pr), pmin(p1 - pr, ps - p2));
    double slope = 2.0 * par[P_K] * xs * root_slope(pmax(0.25 * drop, 0.0), lam);
    double leak = 2.0 * par[P_GI] + par[P_GE];
    if (!isinf(par[P_RELIEF]))
        leak += 2.0 * par[P_RSLOPE];
    int backlash = par[P_BACKLASH] > 0.0;
    double th = backlash ? z[idx[5]] : z[idx[0]];
    double v_min = par[P_V0] - par[P_D] * fabs(th);
    double rate = par[P_BETA] / pmax(v_min, 1e-300) * (slope + leak);
    double vane = backlash ? par[P_IVANE] : par[P_I];
    double arm = par[P_BV] / vane;
    if (par[P_TS] > 0.0)
        arm += par[P_TS] / (par[P_WSTICK] * vane);
    arm += sqrt(par[P_KSTOP] / vane) + par[P_BSTOP] / vane;
    if (backlash) {
        double reduced = par[P_IVANE] * par[P_IBAR] / par[P_I];
        arm += sqrt(par[P_KSEAL] / reduced) + par[P_BSEAL] / reduced;
    }
    return pmax(rate, arm);
}

long physics_substeps(const double *z, const long *idx, const double *par, double h,
                      double rate_step)
{
    long n = (long)ceil(h * physics_rate(z, idx, par) / rate_step);
    return n > 1 ? n : 1;
}

int physics_violation(const double *z, const long *idx, const double *par)
{
    double th = par[P_BACKLASH] > 0.0 ? z[idx[5]] : z[idx[0]];
    if (!(fabs(th) <= par[P_STOP] + par[P_OVERRUN]))
        return PHYSICS_TRAVEL;
    return 0;
}

int physics_state(const double *z, const long *idx, const double *par, int nz, double *out)
{
    double p1s, p2s;
    chamber_pressures(z, idx, par, &p1s, &p2s);
    double p1 = vapour_floor(p1s, par[P_PVAP], par[P_VBAND]);
    double p2 = vapour_floor(p2s, par[P_PVAP], par[P_VBAND]);
    if (p1 == p1s && p2 == p2s)
        return 0;
    for (int c = 0; c < nz; c++)
        out[c] = z[c];
    out[idx[2]] = p1 - p2;
    out[idx[4]] = 0.5 * (p1 + p2) - 0.5 * (par[P_PS] + par[P_PR]);
    return 1;
}
