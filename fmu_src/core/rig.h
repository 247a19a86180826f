/* The plant: drill string coupled to the top drive and its control mode. Part of the solver
 * core: knows nothing of FMI.
 *
 * Modes (docs/model.md, "Top drive"):
 *   PI            the PI speed controller on the filtered set-point;
 *   TORQUE_INPUT  the motor torque from outside;
 *   SOFT_TORQUE   the PI speed controller, its reference lowered by the measured surface
 *                 torque through a band-pass around the stick-slip frequency, over an
 *                 impedance: the top drive absorbs torsional waves near that frequency;
 *   Z_TORQUE      the same with a high-pass (broad band above a low corner): the top drive's
 *                 speed answers the surface torque with the admittance 1/Z, Z the drill pipe's
 *                 characteristic impedance (impedance matching, a wave absorber);
 *   SWITCHING     the paper's section VI-B: the stiff PI (stage 1, a large input that breaks
 *                 the string free) until every node of the string is in the kinetic branch
 *                 of the friction law (omega > omega_c along the whole string, from the
 *                 solver's own state), then Z_TORQUE (stage 2), which absorbs the breakaway
 *                 waves; in stage 2 the Coulomb disturbance is the constant mu_k torque. Back
 *                 to stage 1 should a node fall into the stick band. The transfers are
 *                 bumpless (the PI integral moves so that the motor torque is continuous);
 *   SPEED_INPUT   the top drive's speed from outside (a measured speed trace): imposed at the
 *                 top of the string instead of the top drive's equation; the motor torque
 *                 is then what the top drive's balance implies,
 *                 tau_m = tau_surface + J_TD*d(omega_td)/dt. */
#ifndef DS_RIG_H
#define DS_RIG_H

#include <stddef.h>

#include "drillstring.h"
#include "topdrive.h"

typedef enum {
    DS_CONTROL_PI = 0,
    DS_CONTROL_TORQUE_INPUT = 1,
    DS_CONTROL_SOFT_TORQUE = 2,
    DS_CONTROL_Z_TORQUE = 3,
    DS_CONTROL_SWITCHING = 4,
    DS_CONTROL_SPEED_INPUT = 5
} DsControlMode;
#define DS_CONTROL_N_MODES 6

/* Parameters of the stick-slip mitigation modes. A value 0 where allowed means "from the
 * string": the drill pipe's (top section's) characteristic impedance Z = J*sqrt(G*rho), the
 * lowest torsional mode of the string with the top held and the bit free. */
typedef struct DsMitigationConfig {
    double z_impedance;   /* zTorque: Z of the admittance 1/Z [N*m*s/rad]; 0 = top section's */
    double z_cutoff;      /* zTorque: corner of the high-pass on the torque feedback [rad/s];
                           * 0 = a quarter of the lowest mode */
    double st_impedance;  /* softTorque: impedance of the band [N*m*s/rad]; 0 = top section's */
    double st_frequency;  /* softTorque: centre of the band-pass [rad/s]; 0 = lowest mode */
    double st_damping;    /* softTorque: relative damping of the band-pass [-] */
} DsMitigationConfig;

typedef struct DsRig {
    DsString *string;
    DsTopDrive td;
    DsControlMode mode;
    double tau_m;        /* motor torque applied over the last step [N*m] */
    /* resolved mitigation settings */
    double z_fb;         /* impedance of the active feedback [N*m*s/rad] (zTorque/switching or softTorque) */
    double hp_cutoff;    /* high-pass corner used [rad/s] */
    double hp_coef;      /* 1 - exp(-hp_cutoff*dt) */
    double bp_b0, bp_a1, bp_a2; /* band-pass biquad (bilinear), normalised by a0; b1 = 0, b2 = -b0 */
    double zeta_top;     /* characteristic impedance of the top section [N*m*s/rad] */
    double mode_freq;    /* lowest torsional mode, top held, bit free [rad/s] */
    double bp_freq;      /* band-pass centre used [rad/s] */
    /* dynamic state of the feedback filters and the switching stage */
    double hp_low;       /* low-passed surface torque (high-pass = tau - hp_low) [N*m] */
    double bp_u1, bp_u2, bp_y1, bp_y2; /* biquad history */
    double feedback;     /* filtered torque fed back at the last step [N*m] */
    int stage;           /* switching: 1 (PI) or 2 (zTorque); other modes: 0 */
    int kinetic_prev;    /* switching: the previous step's nodes were all kinetic */
    long switches;       /* switching: stage changes so far */
    /* speed input: the top drive's speed moves linearly from ramp_from to ramp_to over
     * ramp_steps solver steps (ds_rig_speed_target), ramp_done of them taken */
    double ramp_from, ramp_to, ramp_steps;
    long ramp_done;
} DsRig;

/* Validate the top-drive and mitigation settings against the string's grid (explicit
 * coupling limit) and set the rig at rest. Returns 0, or -1 with a message naming the variable
 * and the limit. mit may be NULL for the PI and torque-input modes. */
int ds_rig_init(DsRig *rig, DsString *string, const DsTopDriveConfig *td, DsControlMode mode,
                const DsMitigationConfig *mit, char *err, size_t errlen);

/* One solver step with the set-point omega_sp [rad/s] (controller modes) or motor torque
 * tau_m_in [N*m] (torque input), both held over the step; under speed input the next speed of
 * the ramp ds_rig_speed_target set (both arguments unused). */
void ds_rig_step(DsRig *rig, double omega_sp, double tau_m_in);

/* Speed input: from the top drive's present speed, move linearly to omega_td [rad/s] over the
 * next `steps` solver steps (a real number: the step k after this call has the speed at
 * fraction min(k/steps, 1) of the way; steps <= 0 gives omega_td at once), then hold it.
 * Over each solver step the motor torque is tau_surface (held, as the top drive's explicit
 * step has it in the other modes) + J_TD*(speed change)/dt. */
void ds_rig_speed_target(DsRig *rig, double omega_td, double steps);

/* Motor torque at the current time [N*m]. */
double ds_rig_motor_torque(const DsRig *rig, double omega_sp, double tau_m_in);

/* The lowest torsional natural frequency of the string [rad/s] with the top held and the bit
 * free (transfer matrices over the sections' wave lengths on the grid). */
double ds_string_lowest_mode(const DsString *s);

/* The rig's dynamic state beyond the string, for FMU state save/restore. */
size_t ds_rig_state_size(void);
void ds_rig_state_save(const DsRig *rig, void *buf);
void ds_rig_state_load(DsRig *rig, const void *buf);

#endif
