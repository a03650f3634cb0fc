/*
 * kinematics.c - eq. (2) (satsta/kinematics.py): the pitch limit of Assumption 1,
 * R(Theta), T(Theta) and T^-1, the attitude cache of the plant's right-hand side
 * with its angle-addition shortcut, J(eta), J^-1 and J_dot; angle wrapping.
 */
#include "vehicle_internal.h"

#include <math.h>

int vehicle_check_pitch(double theta, char *msg, size_t n)
{
    if (!(fabs(theta) < 0.5 * VEH_PI - VEH_PITCH_MARGIN)) {
        vehicle_message(msg, n,
                "theta = %.17g rad: |theta| must stay below pi/2 - 0.001 "
                "(Assumption 1; J(eta) is singular at +-pi/2)",
                theta);
        return VEH_ERR_PITCH;
    }
    return VEH_OK;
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
