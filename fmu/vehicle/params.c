/*
 * params.c - the vehicle's parameters (satsta/vehicle.py): their validation, in
 * the order and with the field names of satsta.vehicle._validate, and the
 * constant matrices derived from them once (M, M^-1, B, B^+ and transposes).
 */
#include "vehicle_internal.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static const char *const AXIS_NAMES[3] = {"x", "y", "z"};
static const char *const DOF_NAMES[6] = {"x", "y", "z", "phi", "theta", "psi"};

void vehicle_message(char *msg, size_t n, const char *fmt, ...)
{
    va_list ap;
    if (msg == NULL || n == 0) {
        return;
    }
    va_start(ap, fmt);
    vsnprintf(msg, n, fmt, ap);
    va_end(ap);
}

void vehicle_append(char *buf, size_t n, size_t *used, const char *fmt, ...)
{
    va_list ap;
    int w;
    if (*used >= n) {
        return;
    }
    va_start(ap, fmt);
    w = vsnprintf(buf + *used, n - *used, fmt, ap);
    va_end(ap);
    if (w > 0) {
        *used += (size_t)w < n - *used ? (size_t)w : n - *used - 1;
    }
}

int vehicle_first_non_finite(const double *x, int count)
{
    int i;
    for (i = 0; i < count; ++i) {
        if (!isfinite(x[i])) {
            return i;
        }
    }
    return -1;
}

/* Element i of a 3-vector (a body axis) or a 6-vector (a DOF) by name: the FMU
 * variables count from 1 and satsta from 0, so an index would be ambiguous. */
static const char *element_name(int count, int i)
{
    return count == 6 ? DOF_NAMES[i] : AXIS_NAMES[i];
}

static int finite_scalar(const char *where, double x, char *msg, size_t n)
{
    if (!isfinite(x)) {
        vehicle_message(msg, n, "%s: must be finite, got %g", where, x);
        return 0;
    }
    return 1;
}

static int finite_vector(const char *where, const double *x, int count, char *msg, size_t n)
{
    const int i = vehicle_first_non_finite(x, count);
    if (i >= 0) {
        vehicle_message(msg, n, "%s: must be finite, got %g for %s", where, x[i],
                        element_name(count, i));
        return 0;
    }
    return 1;
}

int vehicle_validate(const VehicleParams *p, char *msg, size_t n)
{
    static const char *const nonneg_keys[2] = {"gravity", "buoyancy"};
    const double nonneg_vals[2] = {p->gravity, p->buoyancy};
    const char *const vec_keys[3] = {"added_mass", "linear_damping", "quadratic_damping"};
    const double *const vec_vals[3] = {p->added_mass, p->linear_damping, p->quadratic_damping};
    char list[300], where[VEH_NAME_LEN + 40], field[VEH_NAME_LEN + 60];
    double m_total[6][6], m_sym[36], b[6][VEH_MAX_THRUSTERS], big = 0.0, atol;
    int i, j, k, rank, n_act = 0;

    if (!finite_scalar("mass", p->mass, msg, n)) {
        return VEH_ERR_PARAM;
    }
    if (p->mass <= 0.0) {
        vehicle_message(msg, n, "mass: must be positive, got %.17g", p->mass);
        return VEH_ERR_PARAM;
    }
    k = vehicle_first_non_finite(&p->inertia[0][0], 9);
    if (k >= 0) {
        vehicle_message(msg, n, "inertia: must be finite, got %g for I_%s%s",
                        p->inertia[k / 3][k % 3], AXIS_NAMES[k / 3], AXIS_NAMES[k % 3]);
        return VEH_ERR_PARAM;
    }
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            if (fabs(p->inertia[i][j]) > big) {
                big = fabs(p->inertia[i][j]);
            }
        }
    }
    atol = 1e-12 * (big > 1.0 ? big : 1.0);
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            if (!(fabs(p->inertia[i][j] - p->inertia[j][i]) <= atol)) {
                vehicle_message(msg, n,
                                "inertia: must be symmetric, got I_%s%s = %.17g and I_%s%s = %.17g",
                                AXIS_NAMES[i], AXIS_NAMES[j], p->inertia[i][j], AXIS_NAMES[j],
                                AXIS_NAMES[i], p->inertia[j][i]);
                return VEH_ERR_PARAM;
            }
        }
    }
    if (!vehicle_is_positive_definite(&p->inertia[0][0], 3)) {
        vehicle_message(msg, n, "inertia: must be positive definite");
        return VEH_ERR_PARAM;
    }
    if (!finite_vector("r_g", p->r_g, 3, msg, n) || !finite_vector("r_b", p->r_b, 3, msg, n)) {
        return VEH_ERR_PARAM;
    }
    for (k = 0; k < 2; ++k) {
        if (!finite_scalar(nonneg_keys[k], nonneg_vals[k], msg, n)) {
            return VEH_ERR_PARAM;
        }
        if (nonneg_vals[k] < 0.0) {
            vehicle_message(msg, n, "%s: must be non-negative, got %.17g", nonneg_keys[k],
                            nonneg_vals[k]);
            return VEH_ERR_PARAM;
        }
    }
    for (k = 0; k < 3; ++k) {
        if (!finite_vector(vec_keys[k], vec_vals[k], 6, msg, n)) {
            return VEH_ERR_PARAM;
        }
        if (k > 0) {
            for (i = 0; i < 6; ++i) {
                if (vec_vals[k][i] < 0.0) {
                    vehicle_message(msg, n,
                                    "%s: must be non-negative (dissipative), got %.17g for %s",
                                    vec_keys[k], vec_vals[k][i], DOF_NAMES[i]);
                    return VEH_ERR_PARAM;
                }
            }
        }
    }
    /* The check that matters for added mass: M = M_RB + M_A positive definite. */
    vehicle_mass_matrix(p, m_total);
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            m_sym[i * 6 + j] = 0.5 * (m_total[i][j] + m_total[j][i]);
        }
    }
    if (!vehicle_is_positive_definite(m_sym, 6)) {
        vehicle_message(msg, n, "added_mass: M = M_RB + M_A is not positive definite");
        return VEH_ERR_PARAM;
    }
    for (i = 0; i < 6; ++i) {
        if (p->actuated[i] != 0 && p->actuated[i] != 1) {
            vehicle_message(msg, n, "actuated: expected 6 booleans");
            return VEH_ERR_PARAM;
        }
        n_act += p->actuated[i];
    }
    if (p->n_thrusters <= 0) {
        vehicle_message(msg, n, "thruster: at least one thruster is needed");
        return VEH_ERR_PARAM;
    }
    if (p->n_thrusters > VEH_MAX_THRUSTERS) {
        vehicle_message(msg, n, "thruster: at most %d thrusters are supported, got %d", VEH_MAX_THRUSTERS,
                p->n_thrusters);
        return VEH_ERR_PARAM;
    }
    for (i = 0; i < p->n_thrusters; ++i) {
        const VehicleThruster *t = &p->thruster[i];
        const double *d = t->direction;
        double norm;
        size_t name_len = 0;
        while (name_len < VEH_NAME_LEN && t->name[name_len] != '\0') {
            ++name_len;
        }
        if (name_len > 0) {
            snprintf(where, sizeof where, "thruster[%d] (%.*s)", i, (int)name_len, t->name);
        } else {
            snprintf(where, sizeof where, "thruster[%d]", i);
        }
        snprintf(field, sizeof field, "%s.position", where);
        if (!finite_vector(field, t->position, 3, msg, n)) {
            return VEH_ERR_PARAM;
        }
        snprintf(field, sizeof field, "%s.direction", where);
        if (!finite_vector(field, d, 3, msg, n)) {
            return VEH_ERR_PARAM;
        }
        norm = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (fabs(norm - 1.0) > VEH_UNIT_TOLERANCE) {
            vehicle_message(msg, n, "%s.direction: must be a unit vector, |d| = %.17g", where,
                            norm);
            return VEH_ERR_PARAM;
        }
        snprintf(field, sizeof field, "%s.f_min", where);
        if (!finite_scalar(field, t->f_min, msg, n)) {
            return VEH_ERR_PARAM;
        }
        snprintf(field, sizeof field, "%s.f_max", where);
        if (!finite_scalar(field, t->f_max, msg, n)) {
            return VEH_ERR_PARAM;
        }
        if (!(t->f_min < t->f_max)) {
            vehicle_message(msg, n, "%s: f_min must be below f_max, got %.17g >= %.17g", where,
                            t->f_min, t->f_max);
            return VEH_ERR_PARAM;
        }
        snprintf(field, sizeof field, "%s.time_constant", where);
        if (!finite_scalar(field, t->time_constant, msg, n)) {
            return VEH_ERR_PARAM;
        }
        if (t->time_constant < 0.0) {
            vehicle_message(msg, n, "%s.time_constant: must be non-negative, got %.17g s", where,
                            t->time_constant);
            return VEH_ERR_PARAM;
        }
    }
    vehicle_configuration_matrix(p, b);
    if (vehicle_actuated_rank(CMT(b), p->n_thrusters, p->actuated, &rank) != VEH_OK) {
        vehicle_message(msg, n, "thruster: the SVD of the configuration matrix did not converge");
        return VEH_ERR_NUMERIC;
    }
    if (rank < n_act) {
        size_t used = 0;
        list[0] = '\0';
        for (i = 0; i < 6; ++i) {
            if (p->actuated[i]) {
                vehicle_append(list, sizeof list, &used, "%s'%s'", used ? ", " : "", DOF_NAMES[i]);
            }
        }
        vehicle_message(msg, n,
                "thruster: the configuration matrix is rank-deficient for the actuated DOFs [%s]",
                list);
        return VEH_ERR_PARAM;
    }
    return VEH_OK;
}

int vehicle_init(VehicleModel *v, const VehicleParams *p, char *msg, size_t n)
{
    int i, k, rc = vehicle_validate(p, msg, n);
    if (rc != VEH_OK) {
        return rc;
    }
    memset(v, 0, sizeof *v);
    v->p = *p;
    v->weight = p->mass * p->gravity;
    for (i = 0; i < 3; ++i) {
        v->lever[i] = v->weight * p->r_g[i] - p->buoyancy * p->r_b[i];
    }
    /* M_RB, M and M^-1 are constant; cached because every model evaluation needs
     * them (M_RB for the relative-velocity form with a water current). */
    vehicle_rigid_body_mass(p, v->M_RB);
    vehicle_mass_matrix(p, v->M);
    if (vehicle_mat6_inverse(CM6(v->M), v->M_inv) != VEH_OK) {
        vehicle_message(msg, n, "added_mass: M = M_RB + M_A is singular");
        return VEH_ERR_NUMERIC;
    }
    vehicle_configuration_matrix(p, v->B);
    vehicle_mat6_transpose(CM6(v->M), v->M_T);
    vehicle_mat6_transpose(CM6(v->M_RB), v->M_RB_T);
    vehicle_mat6_transpose(CM6(v->M_inv), v->M_inv_T);
    for (i = 0; i < VEH_MAX_THRUSTERS; ++i) {
        for (k = 0; k < 6; ++k) {
            v->B_T[i][k] = v->B[k][i];
        }
    }
    if (vehicle_configuration_pinv(CMT(v->B), p->n_thrusters, v->B_pinv) != VEH_OK) {
        vehicle_message(msg, n, "thruster: the SVD of the configuration matrix did not converge");
        return VEH_ERR_NUMERIC;
    }
    if (msg != NULL && n > 0) {
        msg[0] = '\0';
    }
    return VEH_OK;
}
