/* Adaptive friction observer (paper section III, eqs. 8-13, Algorithm 1, with the corrections of
 * docs/design.md sections 2 and 5). Part of the solver core: knows nothing of FMI.
 *
 * The observer is a copy of the plant in Riemann invariants (the same DsString solver) driven by
 * the measured motor torque through the top-drive equation (8), with output injection of the
 * top-drive speed error e = omega_td_hat - omega_td_meas:
 *   (8)      omega_hat' = (tau_m - tau_hat(t,0))/J_TD - p_0*e      (a_0 = Z_1/J_TD)
 *   (9-10)   alpha += -dt*p_alpha*e, beta += -dt*p_beta*e at every node update
 *   boundary alpha(t,0) = 2*omega_hat - beta(t,0) - P_0*e + kappa*(nu_f/Z_1 - e_f),
 *            beta on the upper side of each interface -= P_1*e,
 * where nu_f is the filtered torque innovation tau_m - tau_hat(t,0) (kappa = 1 makes the top
 * transparent to errors arriving from below; see docs/observer.md for why it is 0 by default).
 *
 * Adaptation, switched on min_x |omega_hat| against omega_c as in (12)-(13):
 *   (13) the whole string kinematic: mu_k' = l_k * J_TD*p_0*e_f / C,
 *        C the Coulomb torque per unit friction factor (e_f settles at C*(mu_k_hat - mu_k)/(J_TD*p_0)
 *        in steady rotation, so l_k is the convergence rate [1/s]);
 *   (12) a node in the band: mu_s' = l_s * clip(newton, +-delta_s), where newton is the Newton
 *        step on the running mean of e_f^2 (time constant tau_cost) of two twin observers at
 *        mu_s_hat +- delta_s, i.e. a gradient law on e^2 whose sign and scale are measured
 *        rather than assumed; it starts after t_start.
 * Saturation mu_s_hat >= mu_k_hat + delta_s (the lower twin respects mu_s >= mu_k).
 *
 * The twins may run on a coarser grid than the observer (twin_fraction of its cells): three of
 * them then, at mu_s_hat - delta_s, mu_s_hat and mu_s_hat + delta_s, so that the Newton step
 * compares fits made on one grid. A string of n cells costs about n^2 (n nodes, n steps per
 * travel time), so twins at half the cells cost a quarter each. */
#ifndef DS_OBSERVER_H
#define DS_OBSERVER_H

#include <stddef.h>

#include "drillstring.h"

/* The fewest cells of a coarser twin grid (nCells' lower bound). */
#define DS_OBSERVER_MIN_TWIN_CELLS 16

typedef struct DsObserverGains {
    double p0;        /* injection into the top-drive equation (8) [1/s] */
    double P0;        /* injection into alpha(t,0) [-] */
    double p_alpha;   /* distributed injection into alpha, eq. (9) [1/s] */
    double p_beta;    /* distributed injection into beta, eq. (10) [1/s] */
    double P1;        /* injection into beta at each interface [-] */
    double kappa;     /* top-boundary transparency gain on the torque innovation [-] */
    double tau_nu;    /* time constant of the torque-innovation filter [s] */
    double tau_e;     /* time constant of the filter on e used by the adaptation [s] */
    double l_k;       /* rate of (13) [1/s] */
    double l_s;       /* rate of (12) [1/s] */
    double delta_s;   /* offset of the twins in mu_s [-] */
    double tau_cost;  /* time constant of the running mean of e_f^2 [s] */
    double t_start;   /* (12) acts from this time on [s] */
    double gate_delay; /* (12) stays on this long after the string leaves the band [s] */
    double mu_min, mu_max; /* projection bounds of both estimates [-] */
    double twin_fraction; /* the twins' cells over the observer's, in (0, 1]; 1: its grid */
} DsObserverGains;

/* One copy of the plant with its top drive and filters (the observer and its twins). */
typedef struct DsObsCopy {
    DsString *s;
    double omega_hat;     /* top-drive speed [rad/s] */
    double tau_hat;       /* surface torque without the injection [N*m] */
    double e, e_filt;     /* speed error and its filtered value [rad/s] */
    double nu_filt;       /* filtered torque innovation tau_m - tau_hat [N*m] */
    int band_prev, band;  /* a node in the stick band in the last step / the last two steps
                             (kept for the observer copy only: the twins skip it) */
    double cost;          /* running mean of e_filt^2 [rad^2/s^2] */
    /* constants of this copy's grid: solver step [s], filter coefficients 1 - exp(-dt/tau) */
    double dt, c_nu, c_e, c_cost;
} DsObsCopy;

typedef struct DsObserver {
    DsObsCopy ob, tw_hi, tw_lo; /* the observer and its twins at mu_s_hat + and - delta_s */
    DsObsCopy tw_mid;     /* the twin at mu_s_hat, on a coarser twin grid only (s NULL else) */
    long per_sync, per_sync_tw; /* solver steps of the observer / the twins per sync step */
    DsObserverGains g;
    double J;             /* top-drive inertia [kg*m^2] */
    double omega_c;       /* [rad/s] */
    double Z;             /* impedance of the top section [N*m*s] */
    double coulomb;       /* Coulomb torque per unit friction factor C [N*m] */
    /* adaptation state */
    long steps;           /* solver steps taken */
    double t_band;        /* last time the string had a node in the band [s] */
    double newton;        /* last Newton step of (12), before the clip [-] */
    double mu_s_hat, mu_k_hat;
    int gate;             /* 1: (13) active (kinematic), 2: (12) active (band) */
} DsObserver;

/* Check the gains and initial guesses (the messages of ds_observer_create). */
int ds_observer_check(double J_TD, double omega_c, double mu_s_0, double mu_k_0,
                      const DsObserverGains *g, char *err, size_t errlen);

/* Build the observer's three strings from cfg (its mu_s, mu_k are replaced by the initial
 * estimates mu_s_0, mu_k_0). Returns NULL and a message naming the parameter and its limit. */
DsObserver *ds_observer_create(const DsStringConfig *cfg, const DsSurvey *survey,
                               const DsAllocator *al, double J_TD, double mu_s_0, double mu_k_0,
                               const DsObserverGains *gains, char *err, size_t errlen);
void ds_observer_free(DsObserver *o, const DsAllocator *al);

/* One solver step with the measured motor torque [N*m] and top-drive speed [rad/s], held. */
void ds_observer_step(DsObserver *o, double tau_m_meas, double omega_td_meas);

/* Replace both estimates (projected and saturated as by the laws); the start-up stage's copies
 * start from rest this way at a grid point of mu_s. */
void ds_observer_set_estimates(DsObserver *o, double mu_s_hat, double mu_k_hat);

double ds_observer_dt(const DsObserver *o);
double ds_observer_time(const DsObserver *o);

/* Flat copy of the dynamic state (FMU state save/restore). */
size_t ds_observer_state_size(const DsObserver *o);
void ds_observer_state_save(const DsObserver *o, void *buf);
void ds_observer_state_load(DsObserver *o, const void *buf);

#endif
