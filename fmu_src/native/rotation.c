/* rotation.py: angle wrapping, Euler -> quaternion, Rodrigues' formula. */
#include <math.h>

#include "fieldahrs_kernel.h"

#define FA_PI 3.141592653589793
#define FA_TWO_PI (2.0 * FA_PI)

/* rotation.wrap_angle: into (-pi, pi] (NaN, inf: NaN); from 1e15 rad on a * 0.0 (no phase is left) */
FA_FUNC double fa_wrap_angle(double a)
{
    if (fa_fabs(a) < 1e15)
        return a - FA_TWO_PI * fa_ceil((a - FA_PI) / FA_TWO_PI) + 0.0; /* (a zero as +0.0) */
    return a * 0.0;
}

/* rotation.euler_to_quat: quaternion (w, x, y, z) of the ZYX Euler angles, w >= 0 (euler_to_quat_trig) */
FA_FUNC void fa_euler_to_quat(double phi, double theta, double psi, double q[4])
{
    fa_euler_to_quat_trig(phi, theta, psi, q);
}

/* rotation.euler_to_quat_trig: euler_to_quat with the half angles' sines and cosines from fa_sincos */
FA_FUNC void fa_euler_to_quat_trig(double phi, double theta, double psi, double q[4])
{
    double sr, cr, sp, cp, sy, cy;
    fa_sincos3(0.5 * phi, 0.5 * theta, 0.5 * psi, &sr, &cr, &sp, &cp, &sy, &cy);
    fa_quat_of_half_angles(cr, sr, cp, sp, cy, sy, q);
}

/* rotation.quat_of_half_angles: the ZYX quaternion, w >= 0, from the half angles' cosines and sines */
FA_FUNC void fa_quat_of_half_angles(double cr, double sr, double cp, double sp, double cy, double sy, double q[4])
{
    double w = cr * cp * cy + sr * sp * sy;
    double x = sr * cp * cy - cr * sp * sy;
    double y = cr * sp * cy + sr * cp * sy;
    double z = cr * cp * sy - sr * sp * cy;
    if (w < 0.0) {
        q[0] = -w;
        q[1] = -x;
        q[2] = -y;
        q[3] = -z;
        return;
    }
    q[0] = w;
    q[1] = x;
    q[2] = y;
    q[3] = z;
}

/* rotation._rodrigues: exp(S(v)) = I + s S + c S^2, row major (eq. 18's Phi11 with v = -w dt) */
FA_FUNC void fa__rodrigues(double vx, double vy, double vz, double a2, double s, double c, double f[9])
{
    f[0] = 1.0 + c * (vx * vx - a2);
    f[1] = -s * vz + c * vx * vy;
    f[2] = s * vy + c * vx * vz;
    f[3] = s * vz + c * vx * vy;
    f[4] = 1.0 + c * (vy * vy - a2);
    f[5] = -s * vx + c * vy * vz;
    f[6] = -s * vy + c * vx * vz;
    f[7] = s * vx + c * vy * vz;
    f[8] = 1.0 + c * (vz * vz - a2);
}

/* rotation.rodrigues_coefficients: (sin a / a, (1 - cos a) / a²), series below a² = 1e-16 */
FA_FUNC void fa_rodrigues_coefficients(double a2, double sa, double ca, double *s, double *c)
{
    double a;
    if (a2 < 1e-16) {
        *s = 1.0 - a2 / 6.0;
        *c = 0.5 - a2 / 24.0;
        return;
    }
    a = fa_sqrt(a2);
    *s = sa / a;
    *c = (1.0 - ca) / a2;
}

/* rotvec_exp_scalar with the sine and cosine of |v| by fa_sincos_lanes: the exact reduction beyond
 * SINCOS_LIMIT when full (trig.sincos), else sincos_reduced's (meaningless there: the BatchFM
 * lanes, lanes.c, check |v|, returned) */
FA_FUNC double fa__rotvec_exp(double vx, double vy, double vz, int full, double f[9])
{
    double a2 = vx * vx + vy * vy + vz * vz;
    double a = fa_sqrt(a2), sa, ca;
    fa_sincos_lanes(1, &a, full, &sa, &ca);
    fa_rotvec_exp_trig(vx, vy, vz, a2, sa, ca, f);
    return a;
}

/* rotation.rotvec_exp_scalar: exp(S(v)) for one rotation vector */
FA_FUNC void fa_rotvec_exp_scalar(double vx, double vy, double vz, double f[9])
{
    (void)fa__rotvec_exp(vx, vy, vz, 1, f);
}

/* rotation.rotvec_exp_trig: rotvec_exp_scalar from a² and the sine and cosine of |v| */
FA_FUNC void fa_rotvec_exp_trig(double vx, double vy, double vz, double a2, double sa, double ca, double f[9])
{
    double s, c;
    fa_rodrigues_coefficients(a2, sa, ca, &s, &c);
    fa__rodrigues(vx, vy, vz, a2, s, c, f);
}

/* ------------------------------------------------------------------ quaternions (NECF and FMQ) */

/* rotation.quat_multiply: Hamilton product p (x) q */
FA_FUNC void fa_quat_multiply(const double p[4], const double q[4], double o[4])
{
    double pw = p[0], px = p[1], py = p[2], pz = p[3];
    double qw = q[0], qx = q[1], qy = q[2], qz = q[3];
    o[0] = pw * qw - px * qx - py * qy - pz * qz;
    o[1] = pw * qx + px * qw + py * qz - pz * qy;
    o[2] = pw * qy - px * qz + py * qw + pz * qx;
    o[3] = pw * qz + px * qy - py * qx + pz * qw;
}

/* rotation.quat_rotate_inv: R(q)^T v */
FA_FUNC void fa_quat_rotate_inv(const double q[4], const double v[3], double o[3])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double vx = v[0], vy = v[1], vz = v[2];
    o[0] = (1 - 2 * (y * y + z * z)) * vx + 2 * (x * y + w * z) * vy + 2 * (x * z - w * y) * vz;
    o[1] = 2 * (x * y - w * z) * vx + (1 - 2 * (x * x + z * z)) * vy + 2 * (y * z + w * x) * vz;
    o[2] = 2 * (x * z + w * y) * vx + 2 * (y * z - w * x) * vy + (1 - 2 * (x * x + y * y)) * vz;
}

/* rotation.quat_from_rotvec: exp of the rotation vector v */
FA_FUNC void fa_quat_from_rotvec(double vx, double vy, double vz, double q[4])
{
    double a = fa_sqrt(vx * vx + vy * vy + vz * vz), s, sh, ch;
    if (a < 1e-12) {
        q[0] = 1.0 - a * a / 8.0;
        q[1] = 0.5 * vx;
        q[2] = 0.5 * vy;
        q[3] = 0.5 * vz;
        return;
    }
    fa_sincos(0.5 * a, &sh, &ch);
    s = sh / a;
    q[0] = ch;
    q[1] = vx * s;
    q[2] = vy * s;
    q[3] = vz * s;
}

/* rotation.quat_to_euler: ZYX Euler angles of a unit quaternion */
FA_FUNC void fa_quat_to_euler(const double q[4], double e[3])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double phi = fa_atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    double s = 2.0 * (w * y - z * x);
    double theta = fa_asin(s > 1.0 ? 1.0 : (s < -1.0 ? -1.0 : s));
    double psi = fa_atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
    e[0] = fa_wrap_angle(phi);
    e[1] = theta;
    e[2] = fa_wrap_angle(psi);
}
