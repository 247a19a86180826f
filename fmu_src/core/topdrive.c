#include "topdrive.h"

#include <math.h>

void ds_topdrive_init(DsTopDrive *td, const DsTopDriveConfig *cfg, double dt)
{
    td->cfg = *cfg;
    td->dt = dt;
    td->filt_coef = cfg->tf > 0.0 ? -expm1(-dt / cfg->tf) : 1.0;
    td->omega = 0.0;
    td->integ = 0.0;
    td->sp_filt = 0.0;
}

double ds_topdrive_setpoint(const DsTopDrive *td, double omega_sp)
{
    return td->cfg.tf > 0.0 ? td->sp_filt : omega_sp;
}

double ds_topdrive_pi_torque(const DsTopDrive *td, double omega_sp)
{
    double err = ds_topdrive_setpoint(td, omega_sp) - td->omega;
    return td->cfg.kp * err + td->cfg.ki * td->integ;
}

double ds_topdrive_pi_torque_ref(const DsTopDrive *td, double omega_sp, double offset)
{
    double err = (ds_topdrive_setpoint(td, omega_sp) + offset) - td->omega;
    return td->cfg.kp * err + td->cfg.ki * td->integ;
}

void ds_topdrive_advance(DsTopDrive *td, double omega_sp, double tau_m, double tau_surface)
{
    double err = ds_topdrive_setpoint(td, omega_sp) - td->omega;
    td->omega += td->dt * (tau_m - tau_surface) / td->cfg.J;
    td->integ += td->dt * err;
    td->sp_filt += (omega_sp - td->sp_filt) * td->filt_coef;
}

void ds_topdrive_advance_ref(DsTopDrive *td, double omega_sp, double offset, double tau_m,
                             double tau_surface)
{
    double err = (ds_topdrive_setpoint(td, omega_sp) + offset) - td->omega;
    td->omega += td->dt * (tau_m - tau_surface) / td->cfg.J;
    td->integ += td->dt * err;
    td->sp_filt += (omega_sp - td->sp_filt) * td->filt_coef;
}
