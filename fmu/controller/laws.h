/*
 * laws.h - the four tracking laws of the paper in C (Sat-STA, STA, adaptive
 * STA, PID), 6-DOF, in discrete time: the mirror of satsta/laws.py
 * (Controller.sample). Knows nothing of FMI.
 *
 * All laws take eta, eta_dot (measured or estimated), eta_d, eta_d_dot,
 * eta_d_ddot and the *estimated* vehicle, and return the body-frame wrench tau.
 * They share the tracking error e = eta_d - eta (angles wrapped to (-pi, pi]),
 * e_dot = eta_d_dot - eta_dot, the sliding variable sigma = e_dot + Gamma e of
 * eq. (9) and the DOF mask: an uncontrolled DOF gets no earth-frame wrench and
 * its integral or adaptive state keeps its initial value. At sample k the
 * output uses the states of sample k; the states are then advanced over one
 * period with sigma_k held (exact ZOH for the leakage of eq. (12), forward
 * Euler elsewhere).
 *
 * LawController is plain data (no pointers): memcpy it to save and restore the
 * controller state.
 */
#ifndef SATSTA_LAWS_H
#define SATSTA_LAWS_H

#include <stddef.h>

#include "../vehicle/vehicle.h"

/* |sigma| at or below this is rounding noise, and sgn(sigma) is 0 there: at rest sigma
 * is ~1e-21 with a sign that depends on the order of floating-point operations, and
 * the super-twisting integral would amplify that sign into a different trajectory in
 * each implementation (satsta.laws.SIGMA_ZERO). */
#define LAW_SIGMA_ZERO 1e-12

typedef enum { LAW_SAT_STA = 0, LAW_STA = 1, LAW_ASTA = 2, LAW_PID = 3, LAW_COUNT = 4 } LawKind;

/* Every gain of every law, per DOF; a law reads the ones it needs
 * (satsta.laws.SatStaGains, StaGains, AstaGains, PidGains). */
typedef enum {
    LAW_GAIN_GAMMA = 0, /* Gamma of eq. (9)                          sat-sta, sta, asta */
    LAW_GAIN_K1,        /* K1 of eqs. (11), (38)                     sat-sta, sta */
    LAW_GAIN_K2,        /* K2 of eqs. (12), (39)                     sat-sta, sta */
    LAW_GAIN_K3,        /* leakage K3 of eq. (12)                    sat-sta */
    LAW_GAIN_DELTA,     /* saturation level delta of eq. (13)        sat-sta */
    LAW_GAIN_OMEGA,     /* adaptive STA, eqs. (40)-(41)              asta */
                        /* (40) as docs/errata.md, eq. (40) reads it */
    LAW_GAIN_ZETA,
    LAW_GAIN_EPSILON,
    LAW_GAIN_BETA,
    LAW_GAIN_MU,
    LAW_GAIN_K1_MIN,
    LAW_GAIN_ETA_BAR,
    LAW_GAIN_K1_INIT,
    LAW_GAIN_KP,        /* PID of eq. (42), earth frame               pid */
    LAW_GAIN_KI,
    LAW_GAIN_KD,
    LAW_N_GAINS
} LawGainId;

typedef struct {
    double value[LAW_N_GAINS][6];
} LawGains;

enum {
    LAW_OK = 0,
    LAW_ERR_GAIN = 1,  /* unknown law, bad mask, period or gain */
    LAW_ERR_PITCH = 2, /* |theta| too close to pi/2 (Assumption 1) */
    LAW_ERR_INPUT = 3  /* a non-finite input */
};

typedef struct {
    int law;             /* LawKind */
    LawGains gains;
    int mask[6];         /* 0/1: controlled DOFs */
    double period;       /* sample period h, s */
    VehicleModel vehicle; /* the estimated vehicle of the model-based terms */
    double integral[6];  /* Lambda of eqs. (12)/(39); the integral of e for the PID */
    double k1[6];        /* the adaptive gain of the adaptive STA (unused otherwise) */
    double sigma[6];     /* sigma at the last sample (diagnostic; zero for the PID) */
} LawController;

/* "sat-sta", "sta", "asta", "pid" <-> LawKind; -1 / NULL when unknown. */
int laws_law_from_name(const char *name);
const char *laws_law_name(int law);
/* The gain's name as in satsta.laws ("gamma", "k1_min", ...); NULL when unknown. */
const char *laws_gain_name(int gain);
/* Number of gains the law uses and their ids, in the Python dataclass order. */
int laws_gain_ids(int law, const int **ids);

/* Check the law's gains as satsta.laws._check_gains: finite, positive (or
 * non-negative) on the controlled DOFs; messages "law.gain: ...". */
int laws_check_gains(int law, const LawGains *gains, const int mask[6], char *msg, size_t n);

/* Set up a controller (validating law, mask, period and gains) and reset it.
 * estimate must be an initialised VehicleModel; it is copied. */
int laws_init(LawController *c, int law, const LawGains *gains, const int mask[6],
              double period, const VehicleModel *estimate, char *msg, size_t n);

/* Return the law to its initial state (Controller.reset). */
void laws_reset(LawController *c);

/* Compute tau (body frame, 6 values) at one sample and advance the state by one
 * period (Controller.sample). Errors: LAW_ERR_INPUT for a non-finite input
 * (named in msg, e.g. "eta[4]: must be finite, got nan"; the Python reference
 * would propagate the NaN), LAW_ERR_PITCH near theta = +-pi/2. On error the
 * state is unchanged and tau_out is not written. */
int laws_sample(LawController *c, const double eta[6], const double eta_dot[6],
                const double eta_d[6], const double eta_d_dot[6], const double eta_d_ddot[6],
                double tau_out[6], char *msg, size_t n);

#endif /* SATSTA_LAWS_H */
