/* Adaptive friction observer (paper section III, eqs. 8-13, Algorithm 1, with the corrections of
 * DESIGN.md sections 3-4). A copy of the plant in Riemann invariants driven by the measured
 * motor torque, corrected by the top-drive speed error e = omega_td_hat - omega_td_meas, and
 * switched adaptation laws for mu_s and mu_k. Part of the solver core: knows nothing of FMI.
 * The gain design is in docs/observer.md. */
#ifndef DS_OBSERVER_H
#define DS_OBSERVER_H

#include <stddef.h>

#include "drillstring.h"

typedef struct DsObserverGains {
    double p0;        /* injection into the top-drive equation (8) [1/s] */
    double P0;        /* injection into alpha(t,0) [-] */
    double p_alpha;   /* distributed injection into alpha, eq. (9) [1/s] */
    double p_beta;    /* distributed injection into beta, eq. (10) [1/s] */
    double P1;        /* injection into beta at each interface [-] */
    double l_s, l_k;  /* adaptation rates of (12)-(13), normalised [1/s] */
    double tau_e;     /* time constant of the error filter used by the adaptation [s] */
    double mu_min, mu_max; /* projection bounds of both estimates [-] */
} DsObserverGains;

typedef struct DsObserver {
    DsString *string;     /* owned by the caller */
    DsObserverGains g;
    double J;             /* top-drive inertia [kg*m^2] */
    double omega_c;       /* [rad/s] */
    double dt;
    double coulomb;       /* Coulomb torque per unit friction factor [N*m] */
    /* state */
    double omega_hat;     /* observer top-drive speed [rad/s] */
    double e, e_filt;     /* speed error and its filtered value [rad/s] */
    double mu_s_hat, mu_k_hat;
    double min_abs_prev;  /* min |omega_hat| over the nodes updated in the previous step */
    double min_abs;       /* over the last two steps: the whole string */
    double sw;            /* static weight share of the last step (diagnostic) */
    int gate;             /* 1: mu_k adapted (all kinematic), 2: mu_s adapted, 0: neither */
} DsObserver;

/* Returns 0, or -1 with a message naming the parameter and its limit. */
int ds_observer_init(DsObserver *ob, DsString *string, double J_TD, double omega_c,
                     double mu_s_0, double mu_k_0, const DsObserverGains *gains, char *err,
                     size_t errlen);

/* One solver step with the measured motor torque [N*m] and top-drive speed [rad/s], held. */
void ds_observer_step(DsObserver *ob, double tau_m_meas, double omega_td_meas);

#endif
