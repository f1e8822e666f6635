/* front.py: input checks, bias compensation, attitude from the fields. */
#include <math.h>

#include "fieldahrs_kernel.h"

/* front.accel_tilt: roll and pitch from the normalised specific force, inverting eq. (22) */
FA_FUNC void fa_accel_tilt(const double au[3], double *phi, double *theta)
{
    double ax = au[0], ay = au[1], az = au[2];
    *phi = fa_atan2(-ay, -az);
    *theta = fa_atan2(ax, fa_sqrt(ay * ay + az * az));
}

/* front.tilt_yaw: level the field, m_h = Ry(theta) Rx(phi) m, psi = delta - atan2(m_hy, m_hx) */
FA_FUNC double fa_tilt_yaw(double phi, double theta, const double m[3], double declination)
{
    double mx = m[0], my = m[1], mz = m[2];
    double sf, cf, st, ct;
    fa_sincos2(phi, theta, &sf, &cf, &st, &ct);
    double mhx = ct * mx + st * (sf * my + cf * mz);
    double mhy = cf * my - sf * mz;
    return fa_wrap_angle(declination - fa_atan2(mhy, mhx));
}

/* front.field_attitude: roll and pitch of a^u (fa_accel_tilt), then the yaw of m (fa_tilt_yaw);
 * m NULL: *psi untouched */
FA_FUNC void fa_field_attitude(double aux, double auy, double auz, const double *m, double declination, double *phi,
                               double *theta, double *psi)
{
    double au[3];
    au[0] = aux;
    au[1] = auy;
    au[2] = auz;
    fa_accel_tilt(au, phi, theta);
    if (m)
        *psi = fa_tilt_yaw(*phi, *theta, m, declination);
}

static double fa_max3(double a, double b, double c)
{
    /* Python's max(a, b, c): the first, replaced by a later one only if strictly greater */
    double m = a;
    if (b > m)
        m = b;
    if (c > m)
        m = c;
    return m;
}

/* front.check_rate: the step and the gyro of check_inputs ; returns st, outputs dt_ok (the sample is processed at all) and g_ok */
FA_FUNC int fa_check_rate(double gx, double gy, double gz, double dt, double dt_max, double gyro_range, int *dt_ok,
                          int *g_ok_out)
{
    int st = 0, g_ok;
    if (!(dt > 0.0) || dt == INFINITY) {
        if (dt == INFINITY) {
            st = FA_DT_GAP;
        } else {
            *dt_ok = 0;
            *g_ok_out = 0;
            return FA_DT_INVALID;
        }
    } else if (dt > dt_max) {
        st = FA_DT_GAP;
    }
    /* the squared norm, not the sum: (1e300, -1e300, 0) is no rate either */
    g_ok = isfinite(gx * gx + gy * gy + gz * gz) != 0;
    if (!g_ok) {
        st |= FA_GYRO_INVALID;
    } else if (fa_max3(fa_fabs(gx), fa_fabs(gy), fa_fabs(gz)) >= gyro_range) {
        st |= FA_GYRO_INVALID | FA_SATURATED;
        g_ok = 0;
    }
    *dt_ok = 1;
    *g_ok_out = g_ok;
    return st;
}

/* front.check_fields: the accelerometer and the magnetometer of check_inputs ; returns st, outputs a_ok, a^u, |a| (zeros when unusable) and m_ok */
FA_FUNC int fa_check_fields(double ax, double ay, double az, double mx, double my, double mz, double gravity,
                            double acc_tol, double acc_range, double mag_range, int *a_ok_out, double au[3],
                            double *a_norm, int *m_ok_out)
{
    int st = 0, a_ok, m_ok;
    double n2, aux, auy, auz, n;
    /* accelerometer: normalised specific force a^u */
    n2 = ax * ax + ay * ay + az * az;
    a_ok = 0;
    aux = auy = auz = n = 0.0;
    if (!(isfinite(n2) && n2 > 1e-24)) {
        st |= FA_ACC_INVALID;
    } else if (fa_max3(fa_fabs(ax), fa_fabs(ay), fa_fabs(az)) >= acc_range) {
        st |= FA_ACC_INVALID | FA_SATURATED;
    } else {
        n = fa_sqrt(n2);
        if (fa_fabs(n - gravity) > acc_tol * gravity) {
            st |= FA_ACC_NORM;
        } else {
            aux = ax / n;
            auy = ay / n;
            auz = az / n;
            a_ok = 1;
        }
    }
    /* magnetometer (raw) */
    n2 = mx * mx + my * my + mz * mz;
    m_ok = isfinite(n2) && n2 > 1e-24;
    if (!m_ok) {
        st |= FA_MAG_INVALID;
    } else if (fa_max3(fa_fabs(mx), fa_fabs(my), fa_fabs(mz)) >= mag_range) {
        st |= FA_MAG_INVALID | FA_SATURATED;
        m_ok = 0;
    }
    *a_ok_out = a_ok;
    au[0] = aux;
    au[1] = auy;
    au[2] = auz;
    *a_norm = n;
    *m_ok_out = m_ok;
    return st;
}

/* front.check_inputs: validate one sample (status table of base.py), fa_check_rate then, for a
 * sample that is processed at all, fa_check_fields; no side effects */
FA_FUNC int fa_check_inputs(double gx, double gy, double gz, double ax, double ay, double az, double mx, double my,
                    double mz, double dt, double gravity, double acc_tol, double dt_max, double gyro_range,
                    double acc_range, double mag_range, int *dt_ok, int *g_ok_out, int *a_ok_out, double au[3],
                    double *a_norm, int *m_ok_out)
{
    int st = fa_check_rate(gx, gy, gz, dt, dt_max, gyro_range, dt_ok, g_ok_out);
    if (!*dt_ok) {
        *a_ok_out = 0;
        au[0] = au[1] = au[2] = 0.0;
        *a_norm = 0.0;
        *m_ok_out = 0;
        return st;
    }
    return st | fa_check_fields(ax, ay, az, mx, my, mz, gravity, acc_tol, acc_range, mag_range, a_ok_out, au, a_norm,
                                m_ok_out);
}

/* front.compensate: eq. (20), m = m~ - b_m; ok when |m|² >= degenerate2 */
FA_FUNC int fa_compensate(double mx, double my, double mz, double bx, double by, double bz, double degenerate2,
                  double c[3])
{
    double cx = mx - bx, cy = my - by, cz = mz - bz;
    c[0] = cx;
    c[1] = cy;
    c[2] = cz;
    return cx * cx + cy * cy + cz * cz >= degenerate2;
}
