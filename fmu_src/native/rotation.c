/* rotation.py: angle wrapping, Euler -> quaternion, Rodrigues' formula. */
#include <math.h>

#include "fieldahrs_kernel.h"

#define FA_PI 3.141592653589793
#define FA_TWO_PI (2.0 * FA_PI)

/* rotation.wrap_angle: into (-pi, pi] (NaN, inf: NaN); from 1e15 rad on a * 0.0 (no phase is left) */
FA_FUNC double fa_wrap_angle(double a)
{
    if (fabs(a) < 1e15)
        return a - FA_TWO_PI * ceil((a - FA_PI) / FA_TWO_PI);
    return a * 0.0;
}

/* rotation.euler_to_quat: quaternion (w, x, y, z) of the ZYX Euler angles, w >= 0 (libm, as Python) */
FA_FUNC void fa_euler_to_quat(double phi, double theta, double psi, double q[4])
{
    double cr = cos(0.5 * phi), sr = sin(0.5 * phi);
    double cp = cos(0.5 * theta), sp = sin(0.5 * theta);
    double cy = cos(0.5 * psi), sy = sin(0.5 * psi);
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
    a = sqrt(a2);
    *s = sa / a;
    *c = (1.0 - ca) / a2;
}

/* rotation.rotvec_exp_scalar: exp(S(v)) for one rotation vector */
FA_FUNC void fa_rotvec_exp_scalar(double vx, double vy, double vz, double f[9])
{
    double a2 = vx * vx + vy * vy + vz * vz;
    double sa, ca;
    fa_sincos(sqrt(a2), &sa, &ca);
    fa_rotvec_exp_trig(vx, vy, vz, a2, sa, ca, f);
}

/* rotation.rotvec_exp_trig: rotvec_exp_scalar from a² and the sine and cosine of |v| */
FA_FUNC void fa_rotvec_exp_trig(double vx, double vy, double vz, double a2, double sa, double ca, double f[9])
{
    double s, c;
    fa_rodrigues_coefficients(a2, sa, ca, &s, &c);
    fa__rodrigues(vx, vy, vz, a2, s, c, f);
}
