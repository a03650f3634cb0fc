/*
 * laws.c - the four tracking laws (see laws.h), operation for operation as
 * satsta/laws.py: Sat-STA, eqs. (9)-(13); nominal STA, eqs. (37)-(39);
 * adaptive STA, eqs. (38), (40)-(41), with (40) read as docs/errata.md, eq. (40)
 * says; PID with model feed-forward, eq. (42). The errata of docs/errata.md apply:
 * u is the body-frame tau (eqs. (7) and (10)), eta_d_ddot in the bracket of (10),
 * element-wise (11), Gamma e_dot in (37), +Kp e + Ki int e + Kd e_dot in (42).
 */
#include "laws.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *const LAW_NAMES[LAW_COUNT] = {"sat-sta", "sta", "asta", "pid"};

static const char *const GAIN_NAMES[LAW_N_GAINS] = {
    "gamma", "k1", "k2", "k3", "delta", "omega", "zeta", "epsilon",
    "beta", "mu", "k1_min", "eta_bar", "k1_init", "kp", "ki", "kd"};

/* Gains of each law in the order of its Python dataclass, and how many must be
 * strictly positive (the first ones listed in _POSITIVE; the rest >= 0). */
static const int SAT_STA_GAINS[] = {LAW_GAIN_GAMMA, LAW_GAIN_K1, LAW_GAIN_K2, LAW_GAIN_K3,
                                    LAW_GAIN_DELTA};
static const int STA_GAINS[] = {LAW_GAIN_GAMMA, LAW_GAIN_K1, LAW_GAIN_K2};
static const int ASTA_GAINS[] = {LAW_GAIN_GAMMA,   LAW_GAIN_OMEGA,  LAW_GAIN_ZETA,
                                 LAW_GAIN_EPSILON, LAW_GAIN_BETA,   LAW_GAIN_MU,
                                 LAW_GAIN_K1_MIN,  LAW_GAIN_ETA_BAR, LAW_GAIN_K1_INIT};
static const int PID_GAINS[] = {LAW_GAIN_KP, LAW_GAIN_KI, LAW_GAIN_KD};

/* sgn(sigma) with |sigma| <= LAW_SIGMA_ZERO read as 0 (satsta.laws.sigma_sign). */
static double sgn_sigma(double x)
{
    if (fabs(x) <= LAW_SIGMA_ZERO) {
        return 0.0;
    }
    return (double)((x > 0.0) - (x < 0.0));
}

static double sgn(double x)
{
    return (double)((x > 0.0) - (x < 0.0));
}

int laws_law_from_name(const char *name)
{
    int i;
    if (name == NULL) {
        return -1;
    }
    for (i = 0; i < LAW_COUNT; ++i) {
        if (strcmp(name, LAW_NAMES[i]) == 0) {
            return i;
        }
    }
    return -1;
}

const char *laws_law_name(int law)
{
    return (law >= 0 && law < LAW_COUNT) ? LAW_NAMES[law] : NULL;
}

const char *laws_gain_name(int gain)
{
    return (gain >= 0 && gain < LAW_N_GAINS) ? GAIN_NAMES[gain] : NULL;
}

int laws_gain_ids(int law, const int **ids)
{
    switch (law) {
    case LAW_SAT_STA:
        *ids = SAT_STA_GAINS;
        return (int)(sizeof SAT_STA_GAINS / sizeof SAT_STA_GAINS[0]);
    case LAW_STA:
        *ids = STA_GAINS;
        return (int)(sizeof STA_GAINS / sizeof STA_GAINS[0]);
    case LAW_ASTA:
        *ids = ASTA_GAINS;
        return (int)(sizeof ASTA_GAINS / sizeof ASTA_GAINS[0]);
    case LAW_PID:
        *ids = PID_GAINS;
        return (int)(sizeof PID_GAINS / sizeof PID_GAINS[0]);
    default:
        *ids = NULL;
        return 0;
    }
}

int laws_check_gains(int law, const LawGains *gains, const int mask[6], char *msg, size_t n)
{
    const int *ids;
    const int count = laws_gain_ids(law, &ids);
    int k, i;

    if (count == 0) {
        vehicle_message(msg, n, "unknown law %d (known: sat-sta, sta, asta, pid)", law);
        return LAW_ERR_GAIN;
    }
    for (k = 0; k < count; ++k) {
        const double *arr = gains->value[ids[k]];
        /* Every gain of sat-sta, sta and asta must be positive; the PID's >= 0. */
        const int positive = (law != LAW_PID);
        char dofs[40], values[200];
        size_t used = 0, used_values = 0;
        int bad = 0;
        for (i = 0; i < 6; ++i) {
            if (!isfinite(arr[i])) {
                vehicle_message(msg, n,
                        "%s.%s: expected 6 finite values, got %g (DOF index [%d])",
                        LAW_NAMES[law], GAIN_NAMES[ids[k]], arr[i], i);
                return LAW_ERR_GAIN;
            }
        }
        dofs[0] = values[0] = '\0';
        for (i = 0; i < 6; ++i) {
            const int is_bad = positive ? (arr[i] <= 0.0) : (arr[i] < 0.0);
            if (is_bad && mask[i]) {
                vehicle_append(dofs, sizeof dofs, &used, "%s%d", bad ? ", " : "", i);
                vehicle_append(values, sizeof values, &used_values, "%s%.17g", bad ? ", " : "",
                               arr[i]);
                bad = 1;
            }
        }
        if (bad) {
            vehicle_message(msg, n,
                    "%s.%s: must be %s on the controlled DOFs, got [%s] (DOF index [%s])",
                    LAW_NAMES[law], GAIN_NAMES[ids[k]], positive ? "positive" : "non-negative",
                    values, dofs);
            return LAW_ERR_GAIN;
        }
    }
    return LAW_OK;
}

void laws_reset(LawController *c)
{
    int i;
    for (i = 0; i < 6; ++i) {
        c->integral[i] = 0.0;
        c->k1[i] = 0.0;
        c->sigma[i] = 0.0;
        if (c->law == LAW_ASTA && c->mask[i]) {
            c->k1[i] = c->gains.value[LAW_GAIN_K1_INIT][i];
        }
    }
}

int laws_init(LawController *c, int law, const LawGains *gains, const int mask[6],
              double period, const VehicleModel *estimate, char *msg, size_t n)
{
    int i;

    if (law < 0 || law >= LAW_COUNT) {
        vehicle_message(msg, n, "unknown law %d (known: sat-sta, sta, asta, pid)", law);
        return LAW_ERR_GAIN;
    }
    for (i = 0; i < 6; ++i) {
        if (mask[i] != 0 && mask[i] != 1) {
            vehicle_message(msg, n, "mask: expected 6 booleans");
            return LAW_ERR_GAIN;
        }
    }
    if (!(isfinite(period) && period > 0.0)) {
        vehicle_message(msg, n, "period: must be positive and finite, got %.17g", period);
        return LAW_ERR_GAIN;
    }
    if (laws_check_gains(law, gains, mask, msg, n) != LAW_OK) {
        return LAW_ERR_GAIN;
    }
    memset(c, 0, sizeof *c);
    c->law = law;
    c->gains = *gains;
    for (i = 0; i < 6; ++i) {
        c->mask[i] = mask[i];
    }
    c->period = period;
    c->vehicle = *estimate;
    laws_reset(c);
    if (msg != NULL && n > 0) {
        msg[0] = '\0';
    }
    return LAW_OK;
}

/* u_sat of eqs. (11), (13), element-wise (docs/errata.md, eq. (11)), and the update of
 * Lambda by eq. (12). */
static void sat_sta(LawController *c, const double sigma[6], double u[6])
{
    const double *k1 = c->gains.value[LAW_GAIN_K1];
    const double *k2 = c->gains.value[LAW_GAIN_K2];
    const double *k3 = c->gains.value[LAW_GAIN_K3];
    const double *delta = c->gains.value[LAW_GAIN_DELTA];
    const double h = c->period;
    int i;
    for (i = 0; i < 6; ++i) {
        const double s = sgn_sigma(sigma[i]);
        double q = sqrt(fabs(sigma[i]));
        /* sat_delta of eq. (13), as numpy.clip(q, -delta, delta) */
        if (q < -delta[i]) {
            q = -delta[i];
        }
        if (q > delta[i]) {
            q = delta[i];
        }
        u[i] = -k1[i] * q * s + c->integral[i];
        if (c->mask[i]) {
            /* Exact ZOH solution of Lambda_dot = -k2 sgn(sigma) - k3 Lambda over one period. */
            const double decay = exp(-k3[i] * h);
            c->integral[i] = decay * c->integral[i] - (1.0 - decay) / k3[i] * k2[i] * s;
        }
    }
}

/* u_STA of eq. (38) and the update of Lambda by eq. (39). */
static void sta(LawController *c, const double sigma[6], double u[6])
{
    const double *k1 = c->gains.value[LAW_GAIN_K1];
    const double *k2 = c->gains.value[LAW_GAIN_K2];
    const double h = c->period;
    int i;
    for (i = 0; i < 6; ++i) {
        const double s = sgn_sigma(sigma[i]);
        u[i] = -k1[i] * sqrt(fabs(sigma[i])) * s + c->integral[i];
        if (c->mask[i]) {
            c->integral[i] = c->integral[i] - h * k2[i] * s;
        }
    }
}

/* u of eq. (38) with the adaptive gains of eqs. (40)-(41) (docs/errata.md, eq. (40)). */
static void asta(LawController *c, const double sigma[6], double u[6])
{
    const double *omega = c->gains.value[LAW_GAIN_OMEGA];
    const double *zeta = c->gains.value[LAW_GAIN_ZETA];
    const double *eps = c->gains.value[LAW_GAIN_EPSILON];
    const double *beta = c->gains.value[LAW_GAIN_BETA];
    const double *mu = c->gains.value[LAW_GAIN_MU];
    const double *k1_min = c->gains.value[LAW_GAIN_K1_MIN];
    const double *eta_bar = c->gains.value[LAW_GAIN_ETA_BAR];
    const double h = c->period;
    int i;
    for (i = 0; i < 6; ++i) {
        const double s = sgn_sigma(sigma[i]);
        const double k1 = c->k1[i];
        const double k2 = 2.0 * eps[i] * k1 + beta[i] + 4.0 * (eps[i] * eps[i]); /* eq. (41) */
        /* eq. (40), read as the adaptation rate of Shtessel et al. (2012). */
        const double rate = (k1 > k1_min[i])
                                ? omega[i] * sqrt(zeta[i] / 2.0) * sgn(fabs(sigma[i]) - mu[i])
                                : eta_bar[i];
        u[i] = -k1 * sqrt(fabs(sigma[i])) * s + c->integral[i];
        if (c->mask[i]) {
            c->integral[i] = c->integral[i] - h * k2 * s;
            c->k1[i] = k1 + h * rate;
        }
    }
}


static int check_input(const char *name, const double x[6], char *msg, size_t n)
{
    int i;
    for (i = 0; i < 6; ++i) {
        if (!isfinite(x[i])) {
            vehicle_message(msg, n, "%s[%d]: must be finite, got %g", name, i, x[i]);
            return 0;
        }
    }
    return 1;
}

int laws_sample(LawController *c, const double eta[6], const double eta_dot[6],
                const double eta_d[6], const double eta_d_dot[6], const double eta_d_ddot[6],
                double tau_out[6], char *msg, size_t n)
{
    VehicleEarthTerms t;
    double j_inv[6][6], nu[6], e[6], e_dot[6], tau_eta[6], cd[6][6], v1[6], v2[6];
    const double *gamma = c->gains.value[LAW_GAIN_GAMMA];
    int i, k;

    if (!check_input("eta", eta, msg, n) || !check_input("eta_dot", eta_dot, msg, n) ||
        !check_input("eta_d", eta_d, msg, n) || !check_input("eta_d_dot", eta_d_dot, msg, n) ||
        !check_input("eta_d_ddot", eta_d_ddot, msg, n)) {
        return LAW_ERR_INPUT;
    }
    /* The model terms first: a pitch singularity leaves the state untouched. */
    if (vehicle_jacobian_inv(eta, j_inv) != VEH_OK) {
        vehicle_check_pitch(eta[4], msg, n);
        return LAW_ERR_PITCH;
    }
    vehicle_mat6_vec((const double(*)[6])j_inv, eta_dot, nu); /* nu = J^-1 eta_dot */
    if (vehicle_earth_terms(&c->vehicle, eta, nu, &t) != VEH_OK) {
        vehicle_check_pitch(eta[4], msg, n);
        return LAW_ERR_PITCH;
    }
    /* Tracking errors of eq. (9), angle errors wrapped to (-pi, pi]. */
    for (i = 0; i < 6; ++i) {
        e[i] = eta_d[i] - eta[i];
        if (i >= 3) {
            e[i] = vehicle_wrap_angle(e[i]);
        }
        e_dot[i] = eta_d_dot[i] - eta_dot[i];
    }
    for (i = 0; i < 6; ++i) {
        for (k = 0; k < 6; ++k) {
            cd[i][k] = t.C[i][k] + t.D[i][k];
        }
    }

    if (c->law == LAW_PID) {
        /* tau_eta of eq. (42) (docs/errata.md, eq. (42)): D_eta eta_d_dot and
         * +Kp e + Ki int e + Kd e_dot. */
        const double *kp = c->gains.value[LAW_GAIN_KP];
        const double *ki = c->gains.value[LAW_GAIN_KI];
        const double *kd = c->gains.value[LAW_GAIN_KD];
        vehicle_mat6_vec((const double(*)[6])t.M, eta_d_ddot, v1);
        vehicle_mat6_vec((const double(*)[6])cd, eta_d_dot, v2);
        for (i = 0; i < 6; ++i) {
            tau_eta[i] = v1[i] + v2[i] + kp[i] * e[i] + ki[i] * c->integral[i] + kd[i] * e_dot[i];
        }
        for (i = 0; i < 6; ++i) {
            if (c->mask[i]) {
                c->integral[i] = c->integral[i] + c->period * e[i];
            }
        }
    } else {
        double sigma[6], u[6], a[6];
        for (i = 0; i < 6; ++i) {
            sigma[i] = c->mask[i] ? e_dot[i] + gamma[i] * e[i] : 0.0; /* eq. (9) */
            c->sigma[i] = sigma[i];
        }
        if (c->law == LAW_SAT_STA) {
            sat_sta(c, sigma, u);
        } else if (c->law == LAW_STA) {
            sta(c, sigma, u);
        } else {
            asta(c, sigma, u);
        }
        /* eq. (10) (and (37)) as docs/errata.md, eqs. (7) and (10) correct it: eta_d_ddot
         * in the bracket, u is the body-frame tau.
         * G^-1 (a - F) = J^T M_eta (a - F) = J^T [M_eta a + (C_eta + D_eta) eta_dot + g_eta].
         * An uncontrolled DOF gets no desired acceleration: its coupling into the
         * controlled ones through M_eta is left to the disturbance d. */
        for (i = 0; i < 6; ++i) {
            a[i] = c->mask[i] ? eta_d_ddot[i] + gamma[i] * e_dot[i] - u[i] : 0.0;
        }
        vehicle_mat6_vec((const double(*)[6])t.M, a, v1);
        vehicle_mat6_vec((const double(*)[6])cd, eta_dot, v2);
        for (i = 0; i < 6; ++i) {
            tau_eta[i] = v1[i] + v2[i] + t.g[i];
        }
    }
    for (i = 0; i < 6; ++i) {
        if (!c->mask[i]) {
            tau_eta[i] = 0.0;
        }
    }
    /* tau = J^T tau_eta */
    for (i = 0; i < 6; ++i) {
        double s = 0.0;
        for (k = 0; k < 6; ++k) {
            s += t.J[k][i] * tau_eta[k];
        }
        tau_out[i] = s;
    }
    return LAW_OK;
}
