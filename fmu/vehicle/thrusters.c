/*
 * thrusters.c - the thrusters (satsta/thrusters.py): the configuration matrix B,
 * allocation of a wrench within the force limits, the first-order lag, tau = B f.
 */
#include "vehicle_internal.h"

void vehicle_configuration_matrix(const VehicleParams *p, double b[6][VEH_MAX_THRUSTERS])
{
    int i, r;
    int n = p->n_thrusters;
    for (r = 0; r < 6; ++r) {
        for (i = 0; i < VEH_MAX_THRUSTERS; ++i) {
            b[r][i] = 0.0;
        }
    }
    if (n > VEH_MAX_THRUSTERS) {
        n = VEH_MAX_THRUSTERS;
    }
    for (i = 0; i < n; ++i) {
        const double *pos = p->thruster[i].position;
        const double *d = p->thruster[i].direction;
        b[0][i] = d[0];
        b[1][i] = d[1];
        b[2][i] = d[2];
        b[3][i] = pos[1] * d[2] - pos[2] * d[1];
        b[4][i] = pos[2] * d[0] - pos[0] * d[2];
        b[5][i] = pos[0] * d[1] - pos[1] * d[0];
    }
}

int vehicle_allocate(const VehicleModel *v, const double tau[6], int method, double *f)
{
    const int n = v->p.n_thrusters;
    double scale = 1.0;
    int i, r;

    if (method != VEH_ALLOC_SCALE && method != VEH_ALLOC_CLIP) {
        return VEH_ERR_ARG;
    }
    /* The least-norm solution f = B^+ tau reproduces tau whenever no limit is hit. */
    for (i = 0; i < n; ++i) {
        double s = 0.0;
        for (r = 0; r < 6; ++r) {
            s += v->B_pinv[i][r] * tau[r];
        }
        f[i] = s;
    }
    if (method == VEH_ALLOC_SCALE) {
        /* Shrink f uniformly so the wrench keeps its direction; a thruster that
         * cannot push both ways falls back to clipping. */
        for (i = 0; i < n; ++i) {
            const double lo = v->p.thruster[i].f_min, hi = v->p.thruster[i].f_max;
            if (f[i] > hi && hi > 0.0) {
                const double q = hi / f[i];
                if (q < scale) {
                    scale = q;
                }
            } else if (f[i] < lo && lo < 0.0) {
                const double q = lo / f[i];
                if (q < scale) {
                    scale = q;
                }
            }
        }
        for (i = 0; i < n; ++i) {
            f[i] = scale * f[i];
        }
    }
    for (i = 0; i < n; ++i) {
        const double lo = v->p.thruster[i].f_min, hi = v->p.thruster[i].f_max;
        double x = f[i];
        if (x < lo) {
            x = lo;
        }
        if (x > hi) {
            x = hi;
        }
        f[i] = x;
    }
    return VEH_OK;
}

void vehicle_thruster_rate(const VehicleModel *v, const double *f, const double *f_cmd,
                           double *f_dot)
{
    int i;
    for (i = 0; i < v->p.n_thrusters; ++i) {
        const double tc = v->p.thruster[i].time_constant;
        f_dot[i] = (tc > 0.0) ? (f_cmd[i] - f[i]) / tc : 0.0;
    }
}

void vehicle_applied_wrench(const VehicleModel *v, const double *f, double tau[6])
{
    /* Thruster by thruster (column by column of B, rows of B_T) into six sums:
     * each tau[r] adds B[r][i] f[i] in the order i = 0..n-1. */
    const int n = v->p.n_thrusters;
    double s[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    int i, r;
    for (i = 0; i < n; ++i) {
        const double fi = f[i];
        for (r = 0; r < 6; ++r) {
            s[r] += v->B_T[i][r] * fi;
        }
    }
    for (r = 0; r < 6; ++r) {
        tau[r] = s[r];
    }
}
