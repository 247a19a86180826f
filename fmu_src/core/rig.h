/* The plant: drill string coupled to the top drive, with the PI controller (mode 0) or the
 * motor torque from outside (mode 1). Part of the solver core: knows nothing of FMI. */
#ifndef DS_RIG_H
#define DS_RIG_H

#include <stddef.h>

#include "drillstring.h"
#include "topdrive.h"

typedef enum { DS_CONTROL_PI = 0, DS_CONTROL_TORQUE_INPUT = 1 } DsControlMode;

typedef struct DsRig {
    DsString *string;
    DsTopDrive td;
    DsControlMode mode;
    double tau_m;        /* motor torque applied over the last step [N*m] */
} DsRig;

/* Validate the top-drive settings against the string's grid (explicit coupling limit) and
 * set the rig at rest. Returns 0, or -1 with a message naming the variable and the limit. */
int ds_rig_init(DsRig *rig, DsString *string, const DsTopDriveConfig *td, DsControlMode mode,
                char *err, size_t errlen);

/* One solver step with the set-point omega_sp [rad/s] (mode 0) or motor torque tau_m_in
 * [N*m] (mode 1), both held over the step. */
void ds_rig_step(DsRig *rig, double omega_sp, double tau_m_in);

/* Motor torque at the current time [N*m]. */
double ds_rig_motor_torque(const DsRig *rig, double omega_sp, double tau_m_in);

#endif
