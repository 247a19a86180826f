/* Top drive (paper eqs. 6-7): inertia J_TD driven by the motor torque against the surface
 * torque, and the PI speed controller with a first-order set-point filter. Part of the solver
 * core: knows nothing of FMI. */
#ifndef DS_TOPDRIVE_H
#define DS_TOPDRIVE_H

typedef struct DsTopDriveConfig {
    double J;   /* top-drive inertia J_TD [kg*m^2] */
    double kp;  /* proportional gain [N*m*s/rad] */
    double ki;  /* integral gain [N*m/rad] */
    double tf;  /* set-point filter time constant [s]; 0 = no filter */
} DsTopDriveConfig;

typedef struct DsTopDrive {
    DsTopDriveConfig cfg;
    double dt;
    double filt_coef;   /* 1 - exp(-dt/tf) */
    double omega;       /* omega_td [rad/s] */
    double integ;       /* integral of (set-point - omega_td) [rad] */
    double sp_filt;     /* filtered set-point [rad/s], 0 at t = 0 */
} DsTopDrive;

void ds_topdrive_init(DsTopDrive *td, const DsTopDriveConfig *cfg, double dt);

/* Set-point the PI law sees: the filtered one, or the raw one when tf = 0. */
double ds_topdrive_setpoint(const DsTopDrive *td, double omega_sp);

/* PI motor torque tau_m [N*m] at the current state. */
double ds_topdrive_pi_torque(const DsTopDrive *td, double omega_sp);

/* One explicit step of length dt: J_TD*d(omega)/dt = tau_m - tau_surface, the PI integral and
 * the set-point filter. tau_surface is the string's torque at the top, held over the step. */
void ds_topdrive_advance(DsTopDrive *td, double omega_sp, double tau_m, double tau_surface);

/* The same two with the PI's reference shifted by offset [rad/s] (reference = set-point +
 * offset): the torque-feedback modes lower the reference by the filtered surface torque over
 * an impedance. */
double ds_topdrive_pi_torque_ref(const DsTopDrive *td, double omega_sp, double offset);
void ds_topdrive_advance_ref(DsTopDrive *td, double omega_sp, double offset, double tau_m,
                             double tau_surface);

#endif
