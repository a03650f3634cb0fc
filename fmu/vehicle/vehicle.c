/*
 * vehicle.c - the 6-DOF vehicle model in C (see vehicle.h): parameter
 * validation, derived constants, kinematics (eq. 2), body-frame dynamics
 * (eq. 1), earth-frame terms (eq. 3), thruster allocation and lag.
 *
 * Mirrors satsta/{kinematics, dynamics, thrusters, vehicle, angles}.py
 * operation for operation; where numpy uses LAPACK (inv, pinv, eigvalsh,
 * matrix_rank) this file uses small fixed-size routines that agree to rounding:
 *
 *   M^-1   Gauss-Jordan elimination with partial pivoting (numpy: LU, dgesv).
 *   B^+    one-sided (Hestenes) Jacobi SVD of B, or of B^T when n > 6, so the
 *          SVD always runs on at most 6 columns; singular values at or below
 *          1e-15 * sigma_max are dropped, exactly numpy.linalg.pinv's default
 *          cutoff. This handles every rank, so B^+ equals numpy's pinv also
 *          when B is not of full row rank (e.g. fewer than 6 actuated DOFs);
 *          the normal-equation form B^T (B B^T)^-1 would square the condition
 *          number and need full row rank.
 *   rank   the same Jacobi SVD on the actuated rows, with numpy.matrix_rank's
 *          tolerance sigma_max * max(rows, cols) * eps.
 *   PD     Cholesky factorisation (numpy: smallest eigenvalue > 0).
 */
#include "vehicle.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ISO C before C23 does not convert double (*)[k] to const double (*)[k]
 * implicitly; these casts only add the qualifier. */
#define CM3(a) ((const double(*)[3])(a))
#define CM6(a) ((const double(*)[6])(a))
#define CMT(a) ((const double(*)[VEH_MAX_THRUSTERS])(a))

static const char *const DOF_NAMES[6] = {"x", "y", "z", "phi", "theta", "psi"};

/* ------------------------------------------------------------------------ */
/* messages                                                                  */
/* ------------------------------------------------------------------------ */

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

/* ------------------------------------------------------------------------ */
/* small linear algebra                                                      */
/* ------------------------------------------------------------------------ */

static void mat6_mul(const double a[6][6], const double b[6][6], double out[6][6])
{
    int i, j, k;
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            double s = 0.0;
            for (k = 0; k < 6; ++k) {
                s += a[i][k] * b[k][j];
            }
            out[i][j] = s;
        }
    }
}

/* out = a^T b */
static void mat6_tmul(const double a[6][6], const double b[6][6], double out[6][6])
{
    int i, j, k;
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            double s = 0.0;
            for (k = 0; k < 6; ++k) {
                s += a[k][i] * b[k][j];
            }
            out[i][j] = s;
        }
    }
}

/* out = A x from A's transpose a_t (column k of A = row k of a_t), column by
 * column: each out[i] adds its terms in index order k = 0..5 as vehicle_mat6_vec
 * does, with contiguous, packed (SIMD) reads. */
static inline void mat6_t_vec(const double a_t[6][6], const double x[6], double out[6])
{
    double s[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    int i, k;
    for (k = 0; k < 6; ++k) {
        const double xk = x[k];
        for (i = 0; i < 6; ++i) {
            s[i] += a_t[k][i] * xk;
        }
    }
    for (i = 0; i < 6; ++i) {
        out[i] = s[i];
    }
}

void vehicle_mat6_vec(const double a[6][6], const double x[6], double out[6])
{
    int i, k;
    for (i = 0; i < 6; ++i) {
        double s = 0.0;
        for (k = 0; k < 6; ++k) {
            s += a[i][k] * x[k];
        }
        out[i] = s;
    }
}

/* out = a^T */
static void mat6_transpose(const double a[6][6], double out[6][6])
{
    int i, k;
    for (i = 0; i < 6; ++i) {
        for (k = 0; k < 6; ++k) {
            out[k][i] = a[i][k];
        }
    }
}

/* out = a^T x */
static void mat6_tvec(const double a[6][6], const double x[6], double out[6])
{
    int i, k;
    for (i = 0; i < 6; ++i) {
        double s = 0.0;
        for (k = 0; k < 6; ++k) {
            s += a[k][i] * x[k];
        }
        out[i] = s;
    }
}

/* Cholesky test of positive definiteness on the lower triangle of a (dim <= 6). */
static int is_positive_definite(const double *a, int dim)
{
    double l[6][6];
    int i, j, k;
    for (j = 0; j < dim; ++j) {
        double d = a[j * dim + j];
        for (k = 0; k < j; ++k) {
            d -= l[j][k] * l[j][k];
        }
        if (!(d > 0.0)) {
            return 0;
        }
        l[j][j] = sqrt(d);
        for (i = j + 1; i < dim; ++i) {
            double s = a[i * dim + j];
            for (k = 0; k < j; ++k) {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / l[j][j];
        }
    }
    return 1;
}

/* Inverse of a 6x6 matrix by Gauss-Jordan elimination with partial pivoting. */
static int mat6_inverse(const double a[6][6], double inv[6][6])
{
    double w[6][12];
    int i, j, k;
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            w[i][j] = a[i][j];
            w[i][6 + j] = (i == j) ? 1.0 : 0.0;
        }
    }
    for (k = 0; k < 6; ++k) {
        int piv = k;
        double big = fabs(w[k][k]);
        for (i = k + 1; i < 6; ++i) {
            if (fabs(w[i][k]) > big) {
                big = fabs(w[i][k]);
                piv = i;
            }
        }
        if (!(big > 0.0)) {
            return VEH_ERR_NUMERIC;
        }
        if (piv != k) {
            for (j = 0; j < 12; ++j) {
                double t = w[k][j];
                w[k][j] = w[piv][j];
                w[piv][j] = t;
            }
        }
        {
            double d = w[k][k];
            for (j = 0; j < 12; ++j) {
                w[k][j] /= d;
            }
        }
        for (i = 0; i < 6; ++i) {
            if (i != k && w[i][k] != 0.0) {
                double f = w[i][k];
                for (j = 0; j < 12; ++j) {
                    w[i][j] -= f * w[k][j];
                }
            }
        }
    }
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            inv[i][j] = w[i][6 + j];
        }
    }
    return VEH_OK;
}

/*
 * One-sided Jacobi SVD of the m x k matrix g (m <= VEH_MAX_THRUSTERS, k <= 6),
 * in place: on return g = A V = U Sigma (column j has norm sigma[j]) and V is
 * orthogonal, so A = U Sigma V^T.
 */
static int jacobi_svd(double g[VEH_MAX_THRUSTERS][6], int m, int k, double v[6][6],
                      double sigma[6])
{
    const double tol = DBL_EPSILON * (double)m;
    int sweep, i, j, r, rotated = 1;

    for (i = 0; i < k; ++i) {
        for (j = 0; j < k; ++j) {
            v[i][j] = (i == j) ? 1.0 : 0.0;
        }
    }
    for (sweep = 0; sweep < 60 && rotated; ++sweep) {
        rotated = 0;
        for (i = 0; i < k - 1; ++i) {
            for (j = i + 1; j < k; ++j) {
                double alpha = 0.0, beta = 0.0, gamma = 0.0, zeta, t, c, s;
                for (r = 0; r < m; ++r) {
                    alpha += g[r][i] * g[r][i];
                    beta += g[r][j] * g[r][j];
                    gamma += g[r][i] * g[r][j];
                }
                if (gamma == 0.0 || fabs(gamma) <= tol * sqrt(alpha) * sqrt(beta)) {
                    continue;
                }
                rotated = 1;
                /* The rotation that makes columns i and j orthogonal. */
                zeta = (beta - alpha) / (2.0 * gamma);
                t = (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + hypot(1.0, zeta));
                c = 1.0 / sqrt(1.0 + t * t);
                s = c * t;
                for (r = 0; r < m; ++r) {
                    double gi = g[r][i], gj = g[r][j];
                    g[r][i] = c * gi - s * gj;
                    g[r][j] = s * gi + c * gj;
                }
                for (r = 0; r < k; ++r) {
                    double vi = v[r][i], vj = v[r][j];
                    v[r][i] = c * vi - s * vj;
                    v[r][j] = s * vi + c * vj;
                }
            }
        }
    }
    if (rotated) {
        return VEH_ERR_NUMERIC;
    }
    for (j = 0; j < k; ++j) {
        double s = 0.0;
        for (r = 0; r < m; ++r) {
            s += g[r][j] * g[r][j];
        }
        sigma[j] = sqrt(s);
    }
    return VEH_OK;
}

/*
 * Pseudo-inverse of the m x k matrix a (k <= 6) into out (k x m):
 * a V = U Sigma, a^+ = V Sigma^+ U^T, dropping sigma <= VEH_PINV_RCOND sigma_max.
 */
static int pinv_narrow(const double a[VEH_MAX_THRUSTERS][6], int m, int k,
                       double out[6][VEH_MAX_THRUSTERS])
{
    double g[VEH_MAX_THRUSTERS][6], v[6][6], sigma[6], smax = 0.0, cutoff;
    int i, j, r, rc;

    for (r = 0; r < m; ++r) {
        for (j = 0; j < k; ++j) {
            g[r][j] = a[r][j];
        }
    }
    rc = jacobi_svd(g, m, k, v, sigma);
    if (rc != VEH_OK) {
        return rc;
    }
    for (j = 0; j < k; ++j) {
        if (sigma[j] > smax) {
            smax = sigma[j];
        }
    }
    cutoff = VEH_PINV_RCOND * smax;
    for (i = 0; i < k; ++i) {
        for (r = 0; r < m; ++r) {
            double s = 0.0;
            for (j = 0; j < k; ++j) {
                if (sigma[j] > cutoff) {
                    s += v[i][j] * ((g[r][j] / sigma[j]) / sigma[j]);
                }
            }
            out[i][r] = s;
        }
    }
    return VEH_OK;
}

/* B^+ (n x 6) of the 6 x n configuration matrix. */
static int configuration_pinv(const double b[6][VEH_MAX_THRUSTERS], int n,
                              double b_pinv[VEH_MAX_THRUSTERS][6])
{
    double a[VEH_MAX_THRUSTERS][6], ap[6][VEH_MAX_THRUSTERS];
    int i, r, rc;

    memset(a, 0, sizeof a);
    if (n <= 6) {
        /* a = B (6 x n): B^+ = a^+ directly. */
        for (r = 0; r < 6; ++r) {
            for (i = 0; i < n; ++i) {
                a[r][i] = b[r][i];
            }
        }
        rc = pinv_narrow(CM6(a), 6, n, ap);
        if (rc != VEH_OK) {
            return rc;
        }
        for (i = 0; i < n; ++i) {
            for (r = 0; r < 6; ++r) {
                b_pinv[i][r] = ap[i][r];
            }
        }
    } else {
        /* a = B^T (n x 6): (B^T)^+ = (B^+)^T. */
        for (i = 0; i < n; ++i) {
            for (r = 0; r < 6; ++r) {
                a[i][r] = b[r][i];
            }
        }
        rc = pinv_narrow(CM6(a), n, 6, ap);
        if (rc != VEH_OK) {
            return rc;
        }
        for (i = 0; i < n; ++i) {
            for (r = 0; r < 6; ++r) {
                b_pinv[i][r] = ap[r][i];
            }
        }
    }
    return VEH_OK;
}

/* Rank of the actuated rows of B, with numpy.linalg.matrix_rank's tolerance. */
static int actuated_rank(const double b[6][VEH_MAX_THRUSTERS], int n, const int actuated[6],
                         int *rank)
{
    double g[VEH_MAX_THRUSTERS][6], v[6][6], sigma[6], smax = 0.0, tol;
    int rows = 0, i, j, r, rc;

    for (j = 0; j < 6; ++j) {
        if (actuated[j]) {
            for (r = 0; r < n; ++r) {
                g[r][rows] = b[j][r]; /* columns of g = actuated rows of B */
            }
            ++rows;
        }
    }
    *rank = 0;
    if (rows == 0) {
        return VEH_OK;
    }
    rc = jacobi_svd(g, n, rows, v, sigma);
    if (rc != VEH_OK) {
        return rc;
    }
    for (i = 0; i < rows; ++i) {
        if (sigma[i] > smax) {
            smax = sigma[i];
        }
    }
    tol = smax * (double)(rows > n ? rows : n) * DBL_EPSILON;
    for (i = 0; i < rows; ++i) {
        if (sigma[i] > tol) {
            ++*rank;
        }
    }
    return VEH_OK;
}

/* ------------------------------------------------------------------------ */
/* kinematics, eq. (2)  (satsta/kinematics.py)                               */
/* ------------------------------------------------------------------------ */

int vehicle_check_pitch(double theta, char *msg, size_t n)
{
    char num[40];
    if (!(fabs(theta) < 0.5 * VEH_PI - VEH_PITCH_MARGIN)) {
        vehicle_format_double(theta, num, sizeof num);
        vehicle_message(msg, n,
                "theta = %s rad: |theta| must stay below pi/2 - 0.001 "
                "(Assumption 1; J(eta) is singular at +-pi/2)",
                num);
        return VEH_ERR_PITCH;
    }
    return VEH_OK;
}

void vehicle_skew(const double a[3], double s[3][3])
{
    s[0][0] = 0.0;
    s[0][1] = -a[2];
    s[0][2] = a[1];
    s[1][0] = a[2];
    s[1][1] = 0.0;
    s[1][2] = -a[0];
    s[2][0] = -a[1];
    s[2][1] = a[0];
    s[2][2] = 0.0;
}

void vehicle_cross(const double a[3], const double b[3], double out[3])
{
    /* S(a) b with S's zero products left out: adding an exact 0 changes nothing.
     * All reads come before the writes, so out may alias a or b. */
    const double x = a[1] * b[2] - a[2] * b[1];
    const double y = a[2] * b[0] - a[0] * b[2];
    const double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

/* out = a x for a 3x3 matrix, summed in index order; out may alias x. */
static inline void mat3_vec(const double a[3][3], const double x[3], double out[3])
{
    const double x0 = x[0], x1 = x[1], x2 = x[2];
    int i;
    for (i = 0; i < 3; ++i) {
        out[i] = a[i][0] * x0 + a[i][1] * x1 + a[i][2] * x2;
    }
}

/* R(Theta) from precomputed sines and cosines (Fossen 2011, eq. 2.18). */
static inline void rotation_sc(double cf, double sf, double ct, double st, double cp,
                               double sp, double r[3][3])
{
    r[0][0] = cp * ct;
    r[0][1] = -sp * cf + cp * st * sf;
    r[0][2] = sp * sf + cp * cf * st;
    r[1][0] = sp * ct;
    r[1][1] = cp * cf + sf * st * sp;
    r[1][2] = -cp * sf + st * sp * cf;
    r[2][0] = -st;
    r[2][1] = ct * sf;
    r[2][2] = ct * cf;
}

void vehicle_rotation(double phi, double theta, double psi, double r[3][3])
{
    rotation_sc(cos(phi), sin(phi), cos(theta), sin(theta), cos(psi), sin(psi), r);
}

/* T(Theta) from sines and cosines (Fossen 2011, eq. 2.41). tan(theta) = st sec and
 * 1/cos(theta) = sec from one division: the sine and cosine are at hand, so a call
 * of tan() and two more divisions would only cost time (the results agree with
 * satsta.kinematics' math.tan to an ulp or two). */
static inline void euler_rate_sc(double cf, double sf, double ct, double st, double t[3][3])
{
    const double sec = 1.0 / ct, tt = st * sec;
    t[0][0] = 1.0;
    t[0][1] = sf * tt;
    t[0][2] = cf * tt;
    t[1][0] = 0.0;
    t[1][1] = cf;
    t[1][2] = -sf;
    t[2][0] = 0.0;
    t[2][1] = sf * sec;
    t[2][2] = cf * sec;
}

int vehicle_euler_rate(double phi, double theta, double t[3][3])
{
    if (vehicle_check_pitch(theta, NULL, 0) != VEH_OK) {
        return VEH_ERR_PITCH;
    }
    euler_rate_sc(cos(phi), sin(phi), cos(theta), sin(theta), t);
    return VEH_OK;
}

/* R and T from the sines and cosines in att. */
static inline void attitude_matrices(VehicleAttitude *att)
{
    const double *c = att->cos, *s = att->sin;
    rotation_sc(c[0], s[0], c[1], s[1], c[2], s[2], att->R);
    euler_rate_sc(c[0], s[0], c[1], s[1], att->T);
}

int vehicle_attitude(const double eta[6], VehicleAttitude *att)
{
    int j;
    if (vehicle_check_pitch(eta[4], NULL, 0) != VEH_OK) {
        return VEH_ERR_PITCH;
    }
    for (j = 0; j < 3; ++j) {
        /* sin and cos of one local argument: the compiler makes them one sincos call. */
        const double a = eta[3 + j];
        att->angle[j] = a;
        att->sin[j] = sin(a);
        att->cos[j] = cos(a);
    }
    attitude_matrices(att);
    return VEH_OK;
}

/*
 * sin(a0 + d) and cos(a0 + d) from s0 = sin a0 and c0 = cos a0, |d| <= VEH_NEAR_ANGLE:
 *   sin(a0 + d) = s0 + (c0 sin d - s0 (1 - cos d)),
 *   cos(a0 + d) = c0 - (s0 sin d + c0 (1 - cos d)),
 * with sin d and 1 - cos d from their Taylor series to d^7 and d^8 (the first
 * terms left out are below 1e-19 at |d| = 1/32). Written as a small correction
 * to s0 and c0, the result has their accuracy (libm's) plus the rounding of the
 * correction: within about 1.2e-16 (an ulp of 1) of sin(a0 + d) and cos(a0 + d),
 * absolute, which is what R and T, sums of their products, need. (Relative to a
 * value near 0 it is less: 1/cos(theta) at the pitch limit, cos ~ 1e-3, is good
 * to about 1e-13.)
 */
static inline void sincos_near(double s0, double c0, double d, double *s, double *c)
{
    const double d2 = d * d;
    const double sin_d = d + d * d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0 - d2 * (1.0 / 5040.0)));
    const double vers_d =
        d2 * (0.5 + d2 * (-1.0 / 24.0 + d2 * (1.0 / 720.0 - d2 * (1.0 / 40320.0))));
    *s = s0 + (c0 * sin_d - s0 * vers_d);
    *c = c0 - (s0 * sin_d + c0 * vers_d);
}

int vehicle_attitude_near(const double eta[6], const VehicleAttitude *base, VehicleAttitude *att)
{
    int j;
    if (vehicle_check_pitch(eta[4], NULL, 0) != VEH_OK) {
        return VEH_ERR_PITCH;
    }
    for (j = 0; j < 3; ++j) {
        const double a = eta[3 + j], d = a - base->angle[j];
        double s, c;
        if (fabs(d) <= VEH_NEAR_ANGLE) {
            sincos_near(base->sin[j], base->cos[j], d, &s, &c);
        } else {
            s = sin(a);
            c = cos(a);
        }
        att->angle[j] = a;
        att->sin[j] = s;
        att->cos[j] = c;
    }
    attitude_matrices(att);
    return VEH_OK;
}

int vehicle_euler_rate_inv(double phi, double theta, double t[3][3])
{
    double cf, sf, ct, st;
    if (vehicle_check_pitch(theta, NULL, 0) != VEH_OK) {
        return VEH_ERR_PITCH;
    }
    cf = cos(phi);
    sf = sin(phi);
    ct = cos(theta);
    st = sin(theta);
    t[0][0] = 1.0;
    t[0][1] = 0.0;
    t[0][2] = -st;
    t[1][0] = 0.0;
    t[1][1] = cf;
    t[1][2] = ct * sf;
    t[2][0] = 0.0;
    t[2][1] = -sf;
    t[2][2] = ct * cf;
    return VEH_OK;
}

static void block_diag(const double a[3][3], const double b[3][3], double out[6][6])
{
    int i, j;
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            out[i][j] = a[i][j];
            out[i][3 + j] = 0.0;
            out[3 + i][j] = 0.0;
            out[3 + i][3 + j] = b[i][j];
        }
    }
}

int vehicle_jacobian(const double eta[6], double j[6][6])
{
    VehicleAttitude att;
    if (vehicle_attitude(eta, &att) != VEH_OK) {
        return VEH_ERR_PITCH;
    }
    block_diag(CM3(att.R), CM3(att.T), j);
    return VEH_OK;
}

int vehicle_jacobian_inv(const double eta[6], double j_inv[6][6])
{
    double r[3][3], rt[3][3], t_inv[3][3];
    int a, b;
    vehicle_rotation(eta[3], eta[4], eta[5], r);
    if (vehicle_euler_rate_inv(eta[3], eta[4], t_inv) != VEH_OK) {
        return VEH_ERR_PITCH;
    }
    for (a = 0; a < 3; ++a) {
        for (b = 0; b < 3; ++b) {
            rt[a][b] = r[b][a];
        }
    }
    block_diag(CM3(rt), CM3(t_inv), j_inv);
    return VEH_OK;
}

/* eta_dot = J(eta) nu of eq. (2) as its two 3x3 blocks, [R nu_1; T omega], and T
 * omega without the products with T's constant first column [1, 0, 0] (Fossen
 * 2011, eq. 2.41). J's zeros only add exact zeros to J nu, so the values are
 * those of the 6x6 product. */
static inline void eta_dot_at(const VehicleAttitude *att, const double nu[6], double eta_dot[6])
{
    const double(*t)[3] = att->T;
    const double p = nu[3], q = nu[4], r = nu[5];
    mat3_vec(CM3(att->R), nu, eta_dot);
    eta_dot[3] = p + t[0][1] * q + t[0][2] * r;
    eta_dot[4] = t[1][1] * q + t[1][2] * r;
    eta_dot[5] = t[2][1] * q + t[2][2] * r;
}

int vehicle_eta_dot(const double eta[6], const double nu[6], double eta_dot[6])
{
    VehicleAttitude att;
    if (vehicle_attitude(eta, &att) != VEH_OK) {
        return VEH_ERR_PITCH;
    }
    eta_dot_at(&att, nu, eta_dot);
    return VEH_OK;
}

int vehicle_jacobian_dot(const double eta[6], const double nu[6], double out[6][6])
{
    /* R_dot = R S(omega), omega = nu[3:]; T_dot = dT/dphi phi_dot + dT/dtheta theta_dot,
     * with [phi_dot, theta_dot, psi_dot] = T omega. */
    const double phi = eta[3], theta = eta[4];
    const double *w = nu + 3;
    double r[3][3], t[3][3], s[3][3], dt_dphi[3][3], dt_dtheta[3][3];
    double dphi, dtheta, cf, sf, ct, st, tt, sec2;
    int a, b, k;

    vehicle_rotation(phi, theta, eta[5], r);
    if (vehicle_euler_rate(phi, theta, t) != VEH_OK) {
        return VEH_ERR_PITCH;
    }
    dphi = t[0][0] * w[0] + t[0][1] * w[1] + t[0][2] * w[2];
    dtheta = t[1][0] * w[0] + t[1][1] * w[1] + t[1][2] * w[2];
    cf = cos(phi);
    sf = sin(phi);
    ct = cos(theta);
    st = sin(theta);
    tt = st / ct;
    sec2 = 1.0 / (ct * ct);

    dt_dphi[0][0] = 0.0;
    dt_dphi[0][1] = cf * tt;
    dt_dphi[0][2] = -sf * tt;
    dt_dphi[1][0] = 0.0;
    dt_dphi[1][1] = -sf;
    dt_dphi[1][2] = -cf;
    dt_dphi[2][0] = 0.0;
    dt_dphi[2][1] = cf / ct;
    dt_dphi[2][2] = -sf / ct;

    dt_dtheta[0][0] = 0.0;
    dt_dtheta[0][1] = sf * sec2;
    dt_dtheta[0][2] = cf * sec2;
    dt_dtheta[1][0] = 0.0;
    dt_dtheta[1][1] = 0.0;
    dt_dtheta[1][2] = 0.0;
    dt_dtheta[2][0] = 0.0;
    dt_dtheta[2][1] = sf * st * sec2;
    dt_dtheta[2][2] = cf * st * sec2;

    vehicle_skew(w, s);
    for (a = 0; a < 3; ++a) {
        for (b = 0; b < 3; ++b) {
            double sum = 0.0;
            for (k = 0; k < 3; ++k) {
                sum += r[a][k] * s[k][b];
            }
            out[a][b] = sum;
            out[a][3 + b] = 0.0;
            out[3 + a][b] = 0.0;
            out[3 + a][3 + b] = dt_dphi[a][b] * dphi + dt_dtheta[a][b] * dtheta;
        }
    }
    return VEH_OK;
}

/* ------------------------------------------------------------------------ */
/* dynamics, eqs. (1) and (3)  (satsta/dynamics.py)                          */
/* ------------------------------------------------------------------------ */

void vehicle_rigid_body_mass(const VehicleParams *p, double out[6][6])
{
    double s[3][3], ms[3][3];
    int a, b, k;
    vehicle_skew(p->r_g, s);
    for (a = 0; a < 3; ++a) {
        for (b = 0; b < 3; ++b) {
            ms[a][b] = p->mass * s[a][b];
        }
    }
    for (a = 0; a < 3; ++a) {
        for (b = 0; b < 3; ++b) {
            double ss = 0.0;
            for (k = 0; k < 3; ++k) {
                ss += ms[a][k] * s[k][b];
            }
            out[a][b] = (a == b) ? p->mass : 0.0;
            out[a][3 + b] = -p->mass * s[a][b];
            out[3 + a][b] = ms[a][b];
            /* Parallel-axis theorem: inertia about the origin from inertia about the CG. */
            out[3 + a][3 + b] = p->inertia[a][b] - ss;
        }
    }
}

void vehicle_mass_matrix(const VehicleParams *p, double m[6][6])
{
    int i;
    vehicle_rigid_body_mass(p, m);
    for (i = 0; i < 6; ++i) {
        m[i][i] += p->added_mass[i];
    }
}

/* The momentum [a; b] = m nu of an inertia m, from its transpose m_t (column k of
 * m is row k of m_t; VehicleModel.M_T), for C(nu) of Thm 3.2. Each half is
 * grouped as satsta.dynamics.coriolis_of does, a = m11 nu_1 + m12 nu_2 and
 * b = m21 nu_1 + m22 nu_2: the sum over nu_1's columns plus that over nu_2's. */
static inline void momentum_t(const double m_t[6][6], const double nu[6], double p[6])
{
    double s1[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, s2[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    int a, k;
    for (k = 0; k < 3; ++k) {
        const double n1 = nu[k], n2 = nu[3 + k];
        for (a = 0; a < 6; ++a) {
            s1[a] += m_t[k][a] * n1;
            s2[a] += m_t[3 + k][a] * n2;
        }
    }
    for (a = 0; a < 3; ++a) { /* by halves, as the body acceleration reads p */
        p[a] = s1[a] + s2[a];
        p[3 + a] = s1[3 + a] + s2[3 + a];
    }
}

void vehicle_coriolis_of(const double m[6][6], const double nu[6], double c[6][6])
{
    /* Fossen 2011, Thm 3.2: skew-symmetric for every nu. */
    double m_t[6][6], p[6], sa[3][3], sb[3][3];
    int a, b;
    mat6_transpose(m, m_t);
    momentum_t(CM6(m_t), nu, p);
    vehicle_skew(p, sa);
    vehicle_skew(p + 3, sb);
    for (a = 0; a < 3; ++a) {
        for (b = 0; b < 3; ++b) {
            c[a][b] = 0.0;
            c[a][3 + b] = -sa[a][b];
            c[3 + a][b] = -sa[a][b];
            c[3 + a][3 + b] = -sb[a][b];
        }
    }
}

void vehicle_coriolis(const VehicleModel *v, const double nu[6], double c[6][6])
{
    /* C = C_RB + C_A is linear in the inertia, so one call on M. */
    vehicle_coriolis_of(v->M, nu, c);
}

void vehicle_damping(const VehicleModel *v, const double nu[6], double d[6][6])
{
    int i, j;
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            d[i][j] = 0.0;
        }
        d[i][i] = v->p.linear_damping[i] + v->p.quadratic_damping[i] * fabs(nu[i]);
    }
}

/* C(nu) nu for an inertia with momentum p = m nu (momentum_t), as its force half
 * lin and moment half ang, without forming the 6x6 C(nu) of Thm 3.2 (Fossen 2011):
 * C(nu) = [0, -S(a); -S(a), -S(b)] with [a; b] = p, and -S(a) x = x x a, so
 * C(nu) nu = [nu_2 x a; nu_1 x a + nu_2 x b], three cross products instead of a
 * 6x6 matrix and its product with nu. */
static inline void coriolis_force(const double p[6], const double nu[6], double lin[3],
                                  double ang[3])
{
    double t1[3], t2[3];
    int a;
    vehicle_cross(nu + 3, p, lin);
    vehicle_cross(nu, p, t1);
    vehicle_cross(nu + 3, p + 3, t2);
    for (a = 0; a < 3; ++a) {
        ang[a] = t1[a] + t2[a];
    }
}

/* The damping force (D_l + D_q |nu_i|) nu_i of DOF i, the diagonal D(nu) of eq. (1). */
static inline double damping_force(const VehicleModel *v, const double nu[6], int i)
{
    return (v->p.linear_damping[i] + v->p.quadratic_damping[i] * fabs(nu[i])) * nu[i];
}

/* g(eta) from the third row k of R (the earth's down axis in body coordinates). */
static inline void restoring_k(const VehicleModel *v, const double k[3], double out[6])
{
    int a;
    for (a = 0; a < 3; ++a) {
        out[a] = (v->p.buoyancy - v->weight) * k[a];
    }
    vehicle_cross(k, v->lever, out + 3); /* -(lever x k) = k x lever */
}

void vehicle_restoring(const VehicleModel *v, const double eta[6], double g[6])
{
    double r[3][3];
    vehicle_rotation(eta[3], eta[4], eta[5], r);
    restoring_k(v, r[2], g);
}

/* numpy.any(current): a current is given and not all zero (NaN counts as nonzero). */
static int has_current(const double current[3])
{
    return current != NULL && (current[0] != 0.0 || current[1] != 0.0 || current[2] != 0.0);
}

/*
 * nu_dot of eq. (1) in calm water, M^-1 [tau + w - C(nu) nu - D(nu) nu - g(eta)],
 * with g given (we: w, or zeros for none; adding 0.0 changes no value). M^-1 is
 * the constant cached by vehicle_init: solving eq. (1) is one 6x6 product.
 *
 * The 6-vectors are handled as their force and moment halves, rhs is written
 * once per element and the solve follows in the same function: the compiler
 * keeps rhs in registers. (Split across a branch, rhs went through memory in
 * pieces that the solve read back in pairs straddling them; the CPU cannot
 * forward such a read from its store buffer and stalls for ~15 cycles.)
 */
static inline void body_acceleration_calm(const VehicleModel *v, const double nu[6],
                                          const double tau[6], const double we[6],
                                          const double g[6], double nu_dot[6])
{
    double p[6], c_lin[3], c_ang[3], rhs[6];
    int a;
    /* C = C_RB + C_A is linear in the inertia: one C(nu) nu on M. */
    momentum_t(v->M_T, nu, p);
    coriolis_force(p, nu, c_lin, c_ang);
    for (a = 0; a < 3; ++a) {
        rhs[a] = tau[a] - c_lin[a] - damping_force(v, nu, a) - g[a] + we[a];
        rhs[3 + a] =
            tau[3 + a] - c_ang[a] - damping_force(v, nu, 3 + a) - g[3 + a] + we[3 + a];
    }
    mat6_t_vec(v->M_inv_T, rhs, nu_dot);
}

/*
 * The same in a water current (earth frame, R = R(Theta)): the relative-velocity
 * form of satsta.dynamics.body_acceleration (Fossen 2011, 10.3),
 * M^-1 [tau + w - C_RB(nu) nu - C_A(nu_r) nu_r - D(nu_r) nu_r + M_A nu_c_dot - g].
 */
static inline void body_acceleration_current(const VehicleModel *v, const double r[3][3],
                                             const double nu[6], const double tau[6],
                                             const double we[6], const double current[3],
                                             const double g[6], double nu_dot[6])
{
    /* v_c = R^T current (body frame); nu_r = nu - [v_c; 0]; nu_c_dot = [v_c x omega; 0]
     * because the current is fixed in the earth frame. M_A = diag(added_mass), so
     * its momentum and M_A nu_c_dot are elementwise products. */
    const double *m_a = v->p.added_mass;
    double v_c[3], v_c_x_omega[3], nu_r[6], p[6], p_a[6];
    double c_lin[3], c_ang[3], a_lin[3], a_ang[3], rhs[6];
    int a;
    for (a = 0; a < 3; ++a) {
        v_c[a] = r[0][a] * current[0] + r[1][a] * current[1] + r[2][a] * current[2];
        nu_r[a] = nu[a] - v_c[a];
        nu_r[3 + a] = nu[3 + a];
    }
    vehicle_cross(v_c, nu + 3, v_c_x_omega);
    momentum_t(v->M_RB_T, nu, p);
    coriolis_force(p, nu, c_lin, c_ang); /* C_RB(nu) nu */
    for (a = 0; a < 3; ++a) {
        p_a[a] = m_a[a] * nu_r[a];
        p_a[3 + a] = m_a[3 + a] * nu_r[3 + a];
    }
    coriolis_force(p_a, nu_r, a_lin, a_ang); /* C_A(nu_r) nu_r */
    for (a = 0; a < 3; ++a) {
        rhs[a] = tau[a] - c_lin[a] - a_lin[a] - damping_force(v, nu_r, a) +
                 m_a[a] * v_c_x_omega[a] - g[a] + we[a];
        rhs[3 + a] = tau[3 + a] - c_ang[a] - a_ang[a] - damping_force(v, nu_r, 3 + a) -
                     g[3 + a] + we[3 + a];
    }
    mat6_t_vec(v->M_inv_T, rhs, nu_dot);
}

/* eq. (1) with R(Theta) and g(eta) given, calm or in a current; w may be NULL. */
static inline void body_acceleration_g(const VehicleModel *v, const double r[3][3],
                                       const double nu[6], const double tau[6], const double w[6],
                                       const double current[3], const double g[6],
                                       double nu_dot[6])
{
    static const double no_wrench[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    const double *we = (w != NULL) ? w : no_wrench;
    if (has_current(current)) {
        body_acceleration_current(v, r, nu, tau, we, current, g, nu_dot);
    } else {
        body_acceleration_calm(v, nu, tau, we, g, nu_dot);
    }
}

void vehicle_body_acceleration(const VehicleModel *v, const double eta[6], const double nu[6],
                               const double tau[6], const double w[6], const double current[3],
                               double nu_dot[6])
{
    double r[3][3], g[6];
    vehicle_rotation(eta[3], eta[4], eta[5], r);
    restoring_k(v, r[2], g);
    body_acceleration_g(v, CM3(r), nu, tau, w, current, g, nu_dot);
}

int vehicle_earth_terms(const VehicleModel *v, const double eta[6], const double nu[6],
                        VehicleEarthTerms *out)
{
    double j_dot[6][6], c[6][6], m_jinv[6][6], corr[6][6], d[6][6], g[6], tmp[6][6];
    int i, k;

    if (vehicle_jacobian(eta, out->J) != VEH_OK || vehicle_jacobian_inv(eta, out->J_inv) != VEH_OK ||
        vehicle_jacobian_dot(eta, nu, j_dot) != VEH_OK) {
        return VEH_ERR_PITCH;
    }
    /* C_eta's body part: C(nu) - M J^-1 J_dot. */
    vehicle_coriolis(v, nu, c);
    mat6_mul(v->M, CM6(out->J_inv), m_jinv);
    mat6_mul(CM6(m_jinv), CM6(j_dot), corr);
    for (i = 0; i < 6; ++i) {
        for (k = 0; k < 6; ++k) {
            c[i][k] -= corr[i][k];
        }
    }
    vehicle_damping(v, nu, d);
    vehicle_restoring(v, eta, g);

    mat6_tmul(CM6(out->J_inv), v->M, tmp); /* J^-T M J^-1 */
    mat6_mul(CM6(tmp), CM6(out->J_inv), out->M);
    mat6_tmul(CM6(out->J_inv), CM6(c), tmp); /* J^-T C_body J^-1 */
    mat6_mul(CM6(tmp), CM6(out->J_inv), out->C);
    mat6_tmul(CM6(out->J_inv), CM6(d), tmp); /* J^-T D J^-1 */
    mat6_mul(CM6(tmp), CM6(out->J_inv), out->D);
    mat6_tvec(CM6(out->J_inv), g, out->g); /* J^-T g */
    return VEH_OK;
}

/* ------------------------------------------------------------------------ */
/* thrusters  (satsta/thrusters.py)                                          */
/* ------------------------------------------------------------------------ */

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

/* ------------------------------------------------------------------------ */
/* angles  (satsta/angles.py)                                                */
/* ------------------------------------------------------------------------ */

double vehicle_wrap_angle(double a)
{
    const double pi = VEH_PI, two_pi = 2.0 * VEH_PI;
    double m, w;
    /* Angles already in range are returned bit for bit. */
    if (a > -pi && a <= pi) {
        return a;
    }
    if (!isfinite(a)) {
        return NAN;
    }
    /* numpy.mod(a + pi, 2 pi): fmod, moved onto the divisor's sign. */
    m = fmod(a + pi, two_pi);
    if (m != 0.0) {
        if (m < 0.0) {
            m += two_pi;
        }
    } else {
        m = 0.0;
    }
    w = m - pi;
    if (w <= -pi) {
        w += two_pi;
    }
    return w;
}

/* ------------------------------------------------------------------------ */
/* validation and initialisation  (satsta/vehicle.py)                        */
/* ------------------------------------------------------------------------ */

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
    if (!is_positive_definite(&p->inertia[0][0], 3)) {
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
    if (!is_positive_definite(m_sym, 6)) {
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
    if (actuated_rank(CMT(b), p->n_thrusters, p->actuated, &rank) != VEH_OK) {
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
    if (mat6_inverse(CM6(v->M), v->M_inv) != VEH_OK) {
        vehicle_message(msg, n, "added_mass: M = M_RB + M_A is singular");
        return VEH_ERR_NUMERIC;
    }
    vehicle_configuration_matrix(p, v->B);
    mat6_transpose(CM6(v->M), v->M_T);
    mat6_transpose(CM6(v->M_RB), v->M_RB_T);
    mat6_transpose(CM6(v->M_inv), v->M_inv_T);
    for (i = 0; i < VEH_MAX_THRUSTERS; ++i) {
        for (k = 0; k < 6; ++k) {
            v->B_T[i][k] = v->B[k][i];
        }
    }
    if (configuration_pinv(CMT(v->B), p->n_thrusters, v->B_pinv) != VEH_OK) {
        vehicle_message(msg, n, "thruster: the SVD of the configuration matrix did not converge");
        return VEH_ERR_NUMERIC;
    }
    if (msg != NULL && n > 0) {
        msg[0] = '\0';
    }
    return VEH_OK;
}

void vehicle_rates_at(const VehicleModel *v, const VehicleAttitude *att, const double nu[6],
                      const double tau[6], const double w[6], const double current[3],
                      double eta_dot[6], double nu_dot[6])
{
    double g[6];
    eta_dot_at(att, nu, eta_dot);
    restoring_k(v, att->R[2], g);
    body_acceleration_g(v, CM3(att->R), nu, tau, w, current, g, nu_dot);
}

int vehicle_rates(const VehicleModel *v, const double eta[6], const double nu[6],
                  const double tau[6], const double w[6], const double current[3],
                  double eta_dot[6], double nu_dot[6])
{
    /* Same values as vehicle_eta_dot and vehicle_body_acceleration, with the
     * trigonometry of R and T computed once and shared. */
    VehicleAttitude att;
    if (vehicle_attitude(eta, &att) != VEH_OK) {
        return VEH_ERR_PITCH;
    }
    vehicle_rates_at(v, &att, nu, tau, w, current, eta_dot, nu_dot);
    return VEH_OK;
}
