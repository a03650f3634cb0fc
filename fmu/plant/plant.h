/*
 * plant.h - the vehicle plant integrated in time: state x = [eta (6), nu (6),
 * f (n thruster forces)], eq. (2) for eta, eq. (1) with tau = B f for nu and
 * the first-order thruster lag for f, integrated with fixed-step classical RK4.
 * The C mirror of satsta.reference.plant_derivative / rk4_step and of the
 * thruster handling of simulate_reference. Knows nothing of FMI.
 *
 * Plant is plain data (no pointers): memcpy it to save and restore the state.
 */
#ifndef SATSTA_PLANT_H
#define SATSTA_PLANT_H

#include <stddef.h>

#include "../vehicle/vehicle.h"

/* A communication step h_comm is a whole multiple of the internal step h when
 * |round(h_comm/h) h - h_comm| <= PLANT_MULTIPLE_RTOL h_comm, the tolerance of
 * satsta.reference._ratio. */
#define PLANT_MULTIPLE_RTOL 1e-9
/* At most this many substeps per communication step. */
#define PLANT_MAX_SUBSTEPS 1000000000L

enum {
    PLANT_OK = 0,
    PLANT_ERR_PARAM = 1,  /* invalid vehicle parameters (from vehicle_init) */
    PLANT_ERR_PITCH = 2,  /* |theta| reached pi/2 - VEH_PITCH_MARGIN */
    PLANT_ERR_ARG = 3,    /* bad step size or non-finite input */
    PLANT_ERR_DIVERGED = 4 /* the state became non-finite */
};

typedef struct {
    VehicleModel vehicle;   /* the true vehicle */
    int n_state;            /* 12 + n_thrusters */
    double x[VEH_MAX_STATE]; /* [eta, nu, f] */
} Plant;

/* Validate the parameters, derive the model, and set the state to zero. */
int plant_init(Plant *pl, const VehicleParams *p, char *msg, size_t n);

/* Set eta and nu, and f (NULL: zero forces). PLANT_ERR_ARG for a non-finite value. */
int plant_set_state(Plant *pl, const double eta[6], const double nu[6], const double *f,
                    char *msg, size_t n);

/* eta_dot = J(eta) nu of eq. (2) and the produced wrench tau = B f. */
int plant_eta_dot(const Plant *pl, double eta_dot[6]);
void plant_wrench(const Plant *pl, double tau[6]);

/* x_dot of the plant: eq. (2), eq. (1) with tau = B f and external wrench w,
 * f_dot = (f_cmd - f)/T (0 where T = 0). PLANT_ERR_PITCH near theta = +-pi/2. */
int plant_derivative(const VehicleModel *v, const double *x, const double *f_cmd,
                     const double w[6], double *x_dot);

/* One classical RK4 step of length dt with f_cmd and w held; x_out may equal x. */
int plant_rk4_step(const VehicleModel *v, const double *x, const double *f_cmd,
                   const double w[6], double dt, double *x_out);

/* How a communication step h_comm is covered by internal steps h: *n_whole
 * steps of exactly h, then one partial step of *h_last (0 when h_comm is a
 * multiple of h within PLANT_MULTIPLE_RTOL). PLANT_ERR_ARG for h <= 0,
 * h_comm < 0, non-finite values or more than PLANT_MAX_SUBSTEPS steps. */
int plant_substeps(double h_comm, double h, long *n_whole, double *h_last);

/* Advance the plant over h_comm with f_cmd (n values) and w held: thrusters
 * without lag (T = 0) take f_cmd at once, as in simulate_reference; then the
 * substeps of plant_substeps. On error the state is left unchanged. */
int plant_advance(Plant *pl, const double *f_cmd, const double w[6], double h_comm,
                  double h_internal, char *msg, size_t n);

#endif /* SATSTA_PLANT_H */
