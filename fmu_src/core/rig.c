#include "rig.h"

#include <math.h>
#include <stdio.h>

int ds_rig_init(DsRig *rig, DsString *string, const DsTopDriveConfig *td, DsControlMode mode,
                char *err, size_t errlen)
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
    if (mode != DS_CONTROL_PI && mode != DS_CONTROL_TORQUE_INPUT) {
        snprintf(err, errlen, "controlMode = %d is not 0 (PI) or 1 (torque input)", (int)mode);
        return -1;
    }
    const double dt = ds_string_dt(string);
    /* The top drive is stepped explicitly with the surface torque held for the two steps
     * between top-node updates: keep 2*dt*(kp + Z)/J_TD well below 1. */
    const double Z = ds_string_section(string, 0)->Z;
    const double stiff = (mode == DS_CONTROL_PI ? td->kp : 0.0) + Z;
    const double j_min = 4.0 * dt * stiff;
    if (td->J < j_min) {
        snprintf(err, errlen,
                 "J_TD = %g kg.m2 is below the limit %g kg.m2 of the explicit top-drive "
                 "coupling (4*dt*(kp + Z) at dt = %g s); raise J_TD or nCells",
                 td->J, j_min, dt);
        return -1;
    }
    rig->string = string;
    rig->mode = mode;
    rig->tau_m = 0.0;
    ds_topdrive_init(&rig->td, td, dt);
    return 0;
}

double ds_rig_motor_torque(const DsRig *rig, double omega_sp, double tau_m_in)
{
    return rig->mode == DS_CONTROL_PI ? ds_topdrive_pi_torque(&rig->td, omega_sp) : tau_m_in;
}

void ds_rig_step(DsRig *rig, double omega_sp, double tau_m_in)
{
    const double tau_m = ds_rig_motor_torque(rig, omega_sp, tau_m_in);
    ds_topdrive_advance(&rig->td, omega_sp, tau_m, ds_string_tau_top(rig->string));
    ds_string_step(rig->string, rig->td.omega, NULL);
    rig->tau_m = tau_m;
}
