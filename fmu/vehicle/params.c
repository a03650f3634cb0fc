/*
 * params.c - the vehicle's parameters (satsta/vehicle.py): their validation, in
 * the order and with the field names of satsta.vehicle._validate, and the
 * constant matrices derived from them once (M, M^-1, B, B^+ and transposes).
 */
#include "vehicle_internal.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

void vehicle_format_double(double x, char *buf, size_t n)
{
    char tmp[40];
    char digits[24];
    char out[64];
    const char *s;
    int p, nd = 0, exp10, pos = 0, k;

    if (buf == NULL || n == 0) {
        return;
    }
    if (isnan(x)) {
        snprintf(buf, n, "nan");
        return;
    }
    if (isinf(x)) {
        snprintf(buf, n, "%s", x > 0 ? "inf" : "-inf");
        return;
    }
    if (x == 0.0) {
        snprintf(buf, n, "%s", signbit(x) ? "-0.0" : "0.0");
        return;
    }
    /* The shortest correctly rounded digit string that reads back as x. */
    for (p = 1; p <= 17; ++p) {
        snprintf(tmp, sizeof tmp, "%.*e", p - 1, x);
        if (strtod(tmp, NULL) == x) {
            break;
        }
    }
    s = tmp;
    if (*s == '-') {
        out[pos++] = '-';
        ++s;
    }
    while (*s != '\0' && *s != 'e' && *s != 'E') {
        if (*s >= '0' && *s <= '9' && nd < (int)sizeof digits - 1) {
            digits[nd++] = *s;
        }
        ++s;
    }
    exp10 = (*s != '\0') ? atoi(s + 1) : 0;
    while (nd > 1 && digits[nd - 1] == '0') {
        --nd;
    }
    /* Python's repr: scientific when the exponent is < -4 or >= 16. */
    if (exp10 < -4 || exp10 >= 16) {
        out[pos++] = digits[0];
        if (nd > 1) {
            out[pos++] = '.';
            for (k = 1; k < nd; ++k) {
                out[pos++] = digits[k];
            }
        }
        pos += snprintf(out + pos, sizeof out - (size_t)pos, "e%c%02d", exp10 < 0 ? '-' : '+',
                        exp10 < 0 ? -exp10 : exp10);
    } else if (exp10 >= 0) {
        for (k = 0; k <= exp10; ++k) {
            out[pos++] = k < nd ? digits[k] : '0';
        }
        out[pos++] = '.';
        if (nd > exp10 + 1) {
            for (k = exp10 + 1; k < nd; ++k) {
                out[pos++] = digits[k];
            }
        } else {
            out[pos++] = '0';
        }
    } else {
        out[pos++] = '0';
        out[pos++] = '.';
        for (k = 0; k < -exp10 - 1; ++k) {
            out[pos++] = '0';
        }
        for (k = 0; k < nd; ++k) {
            out[pos++] = digits[k];
        }
    }
    out[pos] = '\0';
    snprintf(buf, n, "%s", out);
}

/* Append text to buf (capacity n, *used characters so far); stops when full. */
static void append(char *buf, size_t n, size_t *used, const char *text)
{
    int w;
    if (*used >= n) {
        return;
    }
    w = snprintf(buf + *used, n - *used, "%s", text);
    if (w > 0) {
        *used += (size_t)w < n - *used ? (size_t)w : n - *used - 1;
    }
}

void vehicle_format_list(const double *x, int count, char *buf, size_t n)
{
    char num[40];
    size_t used = 0;
    int i;
    if (buf == NULL || n == 0) {
        return;
    }
    buf[0] = '\0';
    append(buf, n, &used, "[");
    for (i = 0; i < count; ++i) {
        if (i > 0) {
            append(buf, n, &used, ", ");
        }
        vehicle_format_double(x[i], num, sizeof num);
        append(buf, n, &used, num);
    }
    append(buf, n, &used, "]");
}

/* A 3x3 matrix as a nested Python list, "[[1.0, 0.0, 0.0], [...], [...]]". */
static void format_mat3(const double m[3][3], char *buf, size_t n)
{
    char r0[80], r1[80], r2[80];
    vehicle_format_list(m[0], 3, r0, sizeof r0);
    vehicle_format_list(m[1], 3, r1, sizeof r1);
    vehicle_format_list(m[2], 3, r2, sizeof r2);
    snprintf(buf, n, "[%s, %s, %s]", r0, r1, r2);
}

static int all_finite(const double *x, int count)
{
    int i;
    for (i = 0; i < count; ++i) {
        if (!isfinite(x[i])) {
            return 0;
        }
    }
    return 1;
}

static int finite_scalar(const char *where, double x, char *msg, size_t n)
{
    char num[40];
    if (!isfinite(x)) {
        vehicle_format_double(x, num, sizeof num);
        vehicle_message(msg, n, "%s: must be finite, got %s", where, num);
        return 0;
    }
    return 1;
}

static int finite_vector(const char *where, const double *x, int count, char *msg, size_t n)
{
    char list[256];
    if (!all_finite(x, count)) {
        vehicle_format_list(x, count, list, sizeof list);
        vehicle_message(msg, n, "%s: must be finite, got %s", where, list);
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
    char num[40], num2[40], list[300], where[VEH_NAME_LEN + 40], field[VEH_NAME_LEN + 60];
    double m_total[6][6], m_sym[36], b[6][VEH_MAX_THRUSTERS], big = 0.0, atol;
    int i, j, k, rank, n_act = 0;

    if (!finite_scalar("mass", p->mass, msg, n)) {
        return VEH_ERR_PARAM;
    }
    if (p->mass <= 0.0) {
        vehicle_format_double(p->mass, num, sizeof num);
        vehicle_message(msg, n, "mass: must be positive, got %s", num);
        return VEH_ERR_PARAM;
    }
    if (!all_finite(&p->inertia[0][0], 9)) {
        format_mat3(p->inertia, list, sizeof list);
        vehicle_message(msg, n, "inertia: must be finite, got %s", list);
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
                vehicle_message(msg, n, "inertia: must be symmetric");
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
            vehicle_format_double(nonneg_vals[k], num, sizeof num);
            vehicle_message(msg, n, "%s: must be non-negative, got %s", nonneg_keys[k], num);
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
                    vehicle_format_list(vec_vals[k], 6, list, sizeof list);
                    vehicle_message(msg, n, "%s: must be non-negative (dissipative), got %s", vec_keys[k],
                            list);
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
            vehicle_format_double(norm, num, sizeof num);
            vehicle_message(msg, n, "%s.direction: must be a unit vector, |d| = %s", where, num);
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
            vehicle_format_double(t->f_min, num, sizeof num);
            vehicle_format_double(t->f_max, num2, sizeof num2);
            vehicle_message(msg, n, "%s: f_min must be below f_max, got %s >= %s", where, num, num2);
            return VEH_ERR_PARAM;
        }
        snprintf(field, sizeof field, "%s.time_constant", where);
        if (!finite_scalar(field, t->time_constant, msg, n)) {
            return VEH_ERR_PARAM;
        }
        if (t->time_constant < 0.0) {
            vehicle_message(msg, n, "%s.time_constant: must be non-negative", where);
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
                append(list, sizeof list, &used, used ? ", '" : "'");
                append(list, sizeof list, &used, DOF_NAMES[i]);
                append(list, sizeof list, &used, "'");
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
