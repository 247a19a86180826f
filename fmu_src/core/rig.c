#include "rig.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static int uses_feedback(DsControlMode m)
{
    return m == DS_CONTROL_SOFT_TORQUE || m == DS_CONTROL_Z_TORQUE || m == DS_CONTROL_SWITCHING;
}

/* theta at the top for a unit twist at the free bit (tau = 0 there), frequency w: zero at a
 * natural frequency of the string held at the top. Across a section of length L, wave speed c
 * and impedance Z (G*J*k = Z*w), with phi = w*L/c, from its bottom to its top:
 *   theta_top = theta_bot*cos(phi) - tau_bot*sin(phi)/(Z*w),
 *   tau_top   = Z*w*theta_bot*sin(phi) + tau_bot*cos(phi). */
static double top_twist(const DsString *s, double w)
{
    double theta = 1.0, tau = 0.0;
    for (int k = ds_string_n_sections(s) - 1; k >= 0; k--) {
        const DsSectionGrid *g = ds_string_section(s, k);
        const double phi = w * g->length_model / g->c, zw = g->Z * w;
        const double th = theta * cos(phi) - tau * sin(phi) / zw;
        tau = zw * theta * sin(phi) + tau * cos(phi);
        theta = th;
    }
    return theta;
}

double ds_string_lowest_mode(const DsString *s)
{
    double travel = 0.0; /* top-to-bit travel time [s] */
    for (int k = 0; k < ds_string_n_sections(s); k++) {
        const DsSectionGrid *g = ds_string_section(s, k);
        travel += g->length_model / g->c;
    }
    /* the first root lies below the quarter-wave frequency of the string's travel time
     * (pi/(2*travel), reached when the lower sections add no inertia) */
    const double dw = 1e-3 * (0.5 * 3.14159265358979323846 / travel);
    double lo = dw, flo = top_twist(s, lo);
    for (int j = 2; j <= 4000; j++) {
        const double hi = j * dw, fhi = top_twist(s, hi);
        if ((flo > 0.0) != (fhi > 0.0)) {
            double a = lo, b = hi, fa = flo;
            for (int it = 0; it < 80; it++) {
                const double m = 0.5 * (a + b), fm = top_twist(s, m);
                if ((fm > 0.0) == (fa > 0.0)) {
                    a = m;
                    fa = fm;
                } else {
                    b = m;
                }
            }
            return 0.5 * (a + b);
        }
        lo = hi;
        flo = fhi;
    }
    return 0.5 * 3.14159265358979323846 / travel; /* not reached for a physical string */
}

static int check_mitigation(const DsMitigationConfig *m, double dt, char *err, size_t errlen)
{
    const struct { const char *name; double v; int zero_ok; const char *zero; } v[] = {
        {"zTorqueImpedance", m->z_impedance, 1, " (0: the drill pipe's impedance)"},
        {"zTorqueCutoff", m->z_cutoff, 1, " (0: a quarter of the string's lowest torsional mode)"},
        {"softTorqueImpedance", m->st_impedance, 1, " (0: the drill pipe's impedance)"},
        {"softTorqueFrequency", m->st_frequency, 1, " (0: the string's lowest torsional mode)"},
        {"softTorqueDamping", m->st_damping, 0, ""}};
    for (size_t j = 0; j < sizeof v / sizeof v[0]; j++) {
        if (!isfinite(v[j].v)) {
            snprintf(err, errlen, "%s = %g is not finite", v[j].name, v[j].v);
            return -1;
        }
        if (v[j].zero_ok ? v[j].v < 0.0 : !(v[j].v > 0.0)) {
            snprintf(err, errlen, "%s = %g must be %s 0%s", v[j].name, v[j].v,
                     v[j].zero_ok ? ">=" : ">", v[j].zero);
            return -1;
        }
    }
    /* the band-pass is discretised by the bilinear transform, pre-warped at its centre */
    if (m->st_frequency * dt >= 1.0) {
        snprintf(err, errlen,
                 "softTorqueFrequency = %g rad/s must be below %g rad/s (1/solverStep)",
                 m->st_frequency, 1.0 / dt);
        return -1;
    }
    return 0;
}

int ds_rig_init(DsRig *rig, DsString *string, const DsTopDriveConfig *td, DsControlMode mode,
                const DsMitigationConfig *mit, char *err, size_t errlen)
{
    const struct { const char *name; double v; } v[] = {
        {"J_TD", td->J}, {"kp", td->kp}, {"ki", td->ki}, {"setpointTimeConstant", td->tf}};
    for (size_t j = 0; j < sizeof v / sizeof v[0]; j++) {
        if (!isfinite(v[j].v)) {
            snprintf(err, errlen, "%s = %g is not finite", v[j].name, v[j].v);
            return -1;
        }
        if (v[j].v < 0.0 || (j == 0 && v[j].v <= 0.0)) {
            snprintf(err, errlen, "%s = %g must be %s 0", v[j].name, v[j].v, j == 0 ? ">" : ">=");
            return -1;
        }
    }
    if ((int)mode < 0 || (int)mode >= DS_CONTROL_N_MODES) {
        snprintf(err, errlen,
                 "controlMode = %d is not 0 (pi), 1 (torqueInput), 2 (softTorque), 3 (zTorque), "
                 "4 (switching) or 5 (speedInput)",
                 (int)mode);
        return -1;
    }
    const double dt = ds_string_dt(string);
    static const DsMitigationConfig none = {0.0, 1.0, 0.0, 0.0, 1.0};
    if (!mit) {
        if (uses_feedback(mode)) {
            snprintf(err, errlen, "controlMode = %d needs its mitigation settings", (int)mode);
            return -1;
        }
        mit = &none;
    }
    if (check_mitigation(mit, dt, err, errlen) != 0) return -1;

    memset(rig, 0, sizeof *rig);
    const double Z = ds_string_section(string, 0)->Z;
    rig->zeta_top = Z;
    rig->mode_freq = ds_string_lowest_mode(string);
    rig->bp_freq = mit->st_frequency > 0.0 ? mit->st_frequency : rig->mode_freq;
    if (mode == DS_CONTROL_SOFT_TORQUE)
        rig->z_fb = mit->st_impedance > 0.0 ? mit->st_impedance : Z;
    else
        rig->z_fb = mit->z_impedance > 0.0 ? mit->z_impedance : Z;
    rig->hp_cutoff = mit->z_cutoff > 0.0 ? mit->z_cutoff : 0.25 * rig->mode_freq;
    rig->hp_coef = -expm1(-rig->hp_cutoff * dt);
    {
        const double w0 = rig->bp_freq, zf = mit->st_damping;
        const double K = w0 / tan(0.5 * w0 * dt); /* pre-warped: the centre stays at w0 */
        const double a0 = K * K + 2.0 * zf * w0 * K + w0 * w0;
        rig->bp_b0 = 2.0 * zf * w0 * K / a0;
        rig->bp_a1 = (2.0 * w0 * w0 - 2.0 * K * K) / a0;
        rig->bp_a2 = (K * K - 2.0 * zf * w0 * K + w0 * w0) / a0;
    }

    /* The top drive is stepped explicitly with the surface torque held for the two steps
     * between top-node updates: keep 2*dt*(stiffness)/J_TD well below 1. The stiffness is
     * d(tau_surface - tau_m)/d(omega_td): Z, plus kp for the speed controller, plus
     * kp*Z/z_fb for the torque fed back into its reference (filter gain at most 1). */
    double stiff = Z;
    if (mode == DS_CONTROL_PI) stiff += td->kp;
    if (uses_feedback(mode)) stiff += td->kp * (1.0 + Z / rig->z_fb);
    const double j_min = 4.0 * dt * stiff;
    /* an imposed speed has no top-drive equation to step: J_TD only enters its motor torque */
    if (mode != DS_CONTROL_SPEED_INPUT && td->J < j_min) {
        if (uses_feedback(mode))
            snprintf(err, errlen,
                     "J_TD = %g kg.m2 is below the limit %g kg.m2 of the explicit top-drive "
                     "coupling (4*dt*(kp*(1 + Z/Z_feedback) + Z) at dt = %g s, Z_feedback = %g "
                     "N.m.s/rad); raise J_TD, the feedback impedance or nCells",
                     td->J, j_min, dt, rig->z_fb);
        else
            snprintf(err, errlen,
                     "J_TD = %g kg.m2 is below the limit %g kg.m2 of the explicit top-drive "
                     "coupling (4*dt*(kp + Z) at dt = %g s); raise J_TD or nCells",
                     td->J, j_min, dt);
        return -1;
    }
    rig->string = string;
    rig->mode = mode;
    rig->tau_m = 0.0;
    rig->stage = mode == DS_CONTROL_SWITCHING ? 1 : 0;
    ds_topdrive_init(&rig->td, td, dt);
    return 0;
}

/* Whether the torque feedback enters the speed reference now. */
static int feedback_on(const DsRig *rig)
{
    return rig->mode == DS_CONTROL_SOFT_TORQUE || rig->mode == DS_CONTROL_Z_TORQUE ||
           (rig->mode == DS_CONTROL_SWITCHING && rig->stage == 2);
}

double ds_rig_motor_torque(const DsRig *rig, double omega_sp, double tau_m_in)
{
    switch (rig->mode) {
    case DS_CONTROL_TORQUE_INPUT:
        return tau_m_in;
    case DS_CONTROL_SPEED_INPUT:
        return rig->tau_m; /* what the last step's imposed speed change implied */
    case DS_CONTROL_PI:
        return ds_topdrive_pi_torque(&rig->td, omega_sp);
    default:
        return ds_topdrive_pi_torque_ref(&rig->td, omega_sp,
                                         feedback_on(rig) ? -rig->feedback / rig->z_fb : 0.0);
    }
}

/* The filtered surface torque: high-pass (zTorque, switching) or band-pass (softTorque). */
static void update_feedback(DsRig *rig, double tau)
{
    if (rig->mode == DS_CONTROL_SOFT_TORQUE) {
        const double y = rig->bp_b0 * (tau - rig->bp_u2) - rig->bp_a1 * rig->bp_y1 -
                         rig->bp_a2 * rig->bp_y2;
        rig->bp_u2 = rig->bp_u1;
        rig->bp_u1 = tau;
        rig->bp_y2 = rig->bp_y1;
        rig->bp_y1 = y;
        rig->feedback = y;
    } else {
        rig->hp_low += (tau - rig->hp_low) * rig->hp_coef;
        rig->feedback = tau - rig->hp_low;
    }
}

/* Switching: move the PI integral so that the motor torque is continuous across a transfer
 * that adds (to_feedback: stage 1 -> 2) or removes the term -kp*feedback/z_fb. */
static void bumpless(DsRig *rig, int to_feedback)
{
    if (!(rig->td.cfg.ki > 0.0)) return;
    const double shift = rig->td.cfg.kp * rig->feedback / (rig->z_fb * rig->td.cfg.ki);
    rig->td.integ += to_feedback ? shift : -shift;
}

void ds_rig_speed_target(DsRig *rig, double omega_td, double steps)
{
    rig->ramp_from = rig->td.omega;
    rig->ramp_to = omega_td;
    rig->ramp_steps = steps;
    rig->ramp_done = 0;
}

/* Speed input: the ramp's next speed imposed at the top; the motor torque the top drive's
 * balance J_TD*d(omega_td)/dt = tau_m - tau_surface implies over the step. */
static void step_speed(DsRig *rig)
{
    rig->ramp_done++;
    const double f = (double)rig->ramp_done >= rig->ramp_steps
                         ? 1.0
                         : (double)rig->ramp_done / rig->ramp_steps;
    /* (1 - f)*from + f*to is to itself at f = 1: the ramp ends on the input exactly */
    const double omega = (1.0 - f) * rig->ramp_from + f * rig->ramp_to;
    const double tau_s = ds_string_tau_top(rig->string);
    rig->tau_m = tau_s + rig->td.cfg.J * (omega - rig->td.omega) / rig->td.dt;
    rig->td.omega = omega;
    ds_string_step(rig->string, omega, NULL);
}

void ds_rig_step(DsRig *rig, double omega_sp, double tau_m_in)
{
    if (rig->mode == DS_CONTROL_SPEED_INPUT) {
        step_speed(rig);
        return;
    }
    const double tau_s = ds_string_tau_top(rig->string);
    if (uses_feedback(rig->mode)) update_feedback(rig, tau_s);
    const double tau_m = ds_rig_motor_torque(rig, omega_sp, tau_m_in);
    if (rig->mode == DS_CONTROL_PI || rig->mode == DS_CONTROL_TORQUE_INPUT) {
        ds_topdrive_advance(&rig->td, omega_sp, tau_m, tau_s);
    } else {
        ds_topdrive_advance_ref(&rig->td, omega_sp,
                                feedback_on(rig) ? -rig->feedback / rig->z_fb : 0.0, tau_m,
                                tau_s);
    }
    rig->tau_m = tau_m;
    if (rig->mode != DS_CONTROL_SWITCHING) {
        ds_string_step(rig->string, rig->td.omega, NULL);
        return;
    }
    const int below = ds_string_step_flags(rig->string, rig->td.omega, NULL, DS_STEP_BELOW);
    /* a step updates one parity of the nodes: all are in the kinetic branch of the friction
     * law (the speed it compares with omega_c, before the Coulomb force) when two steps in a
     * row are; a single step with a node in the band ends stage 2 */
    const int kinetic = !below;
    if (rig->stage == 1 && kinetic && rig->kinetic_prev) {
        rig->stage = 2;
        rig->switches++;
        bumpless(rig, 1);
    } else if (rig->stage == 2 && !kinetic) {
        rig->stage = 1;
        rig->switches++;
        bumpless(rig, 0);
    }
    rig->kinetic_prev = kinetic;
}

/* ---------------------------------------------------------------- state */

#define RIG_STATE_N 14

size_t ds_rig_state_size(void) { return sizeof(DsTopDrive) + RIG_STATE_N * sizeof(double); }

void ds_rig_state_save(const DsRig *rig, void *buf)
{
    unsigned char *p = buf;
    memcpy(p, &rig->td, sizeof(DsTopDrive));
    p += sizeof(DsTopDrive);
    const double d[RIG_STATE_N] = {rig->tau_m, rig->hp_low, rig->bp_u1, rig->bp_u2,
                                   rig->bp_y1, rig->bp_y2, rig->feedback, (double)rig->stage,
                                   (double)rig->kinetic_prev, (double)rig->switches,
                                   rig->ramp_from, rig->ramp_to, rig->ramp_steps,
                                   (double)rig->ramp_done};
    memcpy(p, d, sizeof d);
}

void ds_rig_state_load(DsRig *rig, const void *buf)
{
    const unsigned char *p = buf;
    memcpy(&rig->td, p, sizeof(DsTopDrive));
    p += sizeof(DsTopDrive);
    double d[RIG_STATE_N];
    memcpy(d, p, sizeof d);
    rig->tau_m = d[0];
    rig->hp_low = d[1];
    rig->bp_u1 = d[2];
    rig->bp_u2 = d[3];
    rig->bp_y1 = d[4];
    rig->bp_y2 = d[5];
    rig->feedback = d[6];
    /* conversions that stay defined whatever the blob holds */
    rig->stage = rig->mode != DS_CONTROL_SWITCHING ? 0 : d[7] == 2.0 ? 2 : 1;
    rig->kinetic_prev = d[8] == 1.0;
    rig->switches = d[9] >= 0.0 && d[9] < 1e15 ? (long)d[9] : 0;
    rig->ramp_from = d[10];
    rig->ramp_to = d[11];
    rig->ramp_steps = d[12];
    rig->ramp_done = d[13] >= 0.0 && d[13] < 1e15 ? (long)d[13] : 0;
}
