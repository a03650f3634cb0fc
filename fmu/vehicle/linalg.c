/*
 * linalg.c - the small dense linear algebra of the vehicle model: the inverse of
 * M, positive definiteness, the pseudo-inverse and rank of the configuration
 * matrix B, transposes, S(a) and a x b in 3-D. The products that the hot paths
 * inline are static inline functions in vehicle_internal.h.
 *
 * Where numpy uses LAPACK (inv, pinv, eigvalsh, matrix_rank) these are small
 * fixed-size routines that agree to rounding:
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
#include "vehicle_internal.h"

#include <float.h>
#include <math.h>
#include <string.h>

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
void vehicle_mat6_transpose(const double a[6][6], double out[6][6])
{
    int i, k;
    for (i = 0; i < 6; ++i) {
        for (k = 0; k < 6; ++k) {
            out[k][i] = a[i][k];
        }
    }
}

/* Cholesky test of positive definiteness on the lower triangle of a (dim <= 6). */
int vehicle_is_positive_definite(const double *a, int dim)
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
int vehicle_mat6_inverse(const double a[6][6], double inv[6][6])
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
int vehicle_configuration_pinv(const double b[6][VEH_MAX_THRUSTERS], int n,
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
int vehicle_actuated_rank(const double b[6][VEH_MAX_THRUSTERS], int n, const int actuated[6],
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
    cross3(a, b, out);
}
