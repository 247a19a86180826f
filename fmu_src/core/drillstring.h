/* Torsional wave model of a multi-section drill string with Coulomb side-force friction
 * (paper eqs. 1-5, docs/design.md section 2): a characteristic solver in Riemann invariants on a
 * diamond lattice. Part of the solver core: knows nothing of FMI.
 *
 * Units are SI: rad/s, N*m, m, s.
 *
 * Lattice. Each section has its own grid step dx_i = c_i*dt, so both invariants move exactly
 * one node per step (CFL = 1). Global node index i runs from 0 (top) to n_nodes-1 (bit);
 * section interfaces are nodes. At step n only the nodes with i+n even are updated, each from
 * alpha of node i-1 and beta of node i+1 of step n-1 (the "diamond" lattice): the other
 * parity is never read, so the odd-even mode of a full-grid scheme cannot arise, and the work
 * halves. Nodes are stored split by parity so the inner loop runs with unit stride.
 *
 * Invariants are stored in speed units: alpha = omega + tau/Z, beta = omega - tau/Z,
 * Z = J*sqrt(G*rho). The source (damping, friction) changes omega only and so adds the same
 * amount to alpha and beta; torque is carried unchanged along the characteristics.
 */
#ifndef DS_DRILLSTRING_H
#define DS_DRILLSTRING_H

#include <stddef.h>

#include "ds_alloc.h"
#include "survey.h"

#define DS_MAX_SECTIONS 8
#define DS_MIN_NODES 16
#define DS_MAX_NODES 400000

typedef enum { DS_NF_GRAVITY = 0, DS_NF_SOFT_STRING = 1 } DsNormalForceModel;

typedef struct DsSection {
    double length; /* [m] */
    double od;     /* outer diameter [m]; contact radius r_o = od/2 */
    double id;     /* inner diameter [m] */
    double G;      /* shear modulus [Pa] */
    double rho;    /* density [kg/m^3] */
} DsSection;

typedef struct DsStringConfig {
    int n_sections;                    /* 1..DS_MAX_SECTIONS, top to bottom */
    DsSection sec[DS_MAX_SECTIONS];
    const char *sec_name[DS_MAX_SECTIONS]; /* for messages, e.g. "pipe", "bha" (may be NULL) */
    double mu_s, mu_k;                 /* static / kinetic side-force friction factors [-] */
    double omega_c;                    /* stick band half width [rad/s] */
    double k_t;                        /* viscous damping [1/s] */
    DsNormalForceModel normal_force;
    double mud_density;                /* [kg/m^3], softString only */
    int n_cells;                       /* requested number of grid steps along the string */
    double sync_step;                  /* the solver step divides this [s] (0.01) */
} DsStringConfig;

/* Per-section grid facts, for reporting and for tests. */
typedef struct DsSectionGrid {
    int first_node;    /* global index of the section's top node */
    int n_steps;       /* grid steps in the section (N_i) */
    double dx;         /* c_i*dt [m] */
    double length_model; /* N_i*dx [m]: the rounded length the waves see */
    double Z;          /* impedance J*sqrt(G*rho) [N*m*s] */
    double c;          /* wave speed [m/s] */
} DsSectionGrid;

typedef struct DsString DsString;

/* Validate the configuration against the survey and build the grid (string at rest).
 * Returns NULL and a message naming the variable and the limit on failure. */
DsString *ds_string_create(const DsStringConfig *cfg, const DsSurvey *survey,
                           const DsAllocator *al, char *err, size_t errlen);
void ds_string_free(DsString *s, const DsAllocator *al);

/* Check a configuration without building it (same messages as ds_string_create). */
int ds_string_check(const DsStringConfig *cfg, const DsSurvey *survey, char *err,
                    size_t errlen);

/* Output injection of an observer (paper eqs. 9-10 and its boundary conditions), each term
 * already multiplied by the step where it is a rate. The plant passes NULL. */
typedef struct DsInjection {
    double alpha;       /* added to every updated alpha [rad/s] (-dt*p_alpha*e) */
    double beta;        /* added to every updated beta [rad/s] (-dt*p_beta*e) */
    double top_alpha;   /* added to alpha(t,0) [rad/s] (-P_0*e) */
    double iface_beta;  /* added to beta on the upper side of each interface [rad/s] (-P_1*e) */
} DsInjection;

/* Advance one solver step with the top-node speed omega_top at the new time level. */
void ds_string_step(DsString *s, double omega_top, const DsInjection *inj);

/* The compiled variants of the step loop. The same C source compiled for the baseline ISA
 * (x86-64: SSE2; aarch64: NEON) and, on x86-64 with GCC or Clang, for AVX2 (4 doubles a
 * lane instead of 2). Every node's update is the same sequence of IEEE operations in both (no
 * FMA: AVX2 does not include it and the build turns contraction off; the sums and minima of
 * the statistics stay in order), so the results are bit-identical; tests force each path. A
 * new string takes the best its CPU supports, or the baseline when the environment variable
 * DRILLSTRING_SIMD is "baseline". */
typedef enum { DS_SIMD_BASELINE = 0, DS_SIMD_AVX2 = 1 } DsSimdPath;
/* The best path this build and CPU can run. */
DsSimdPath ds_simd_best(void);
/* The path a string runs; set another (returns -1, leaving it, when this CPU cannot run it). */
DsSimdPath ds_string_simd(const DsString *s);
int ds_string_set_simd(DsString *s, DsSimdPath path);
/* "baseline" or "avx2". */
const char *ds_simd_name(DsSimdPath path);

/* What a step can report of the speeds of the nodes it updated, after damping and before
 * friction (the speed the friction law compares with omega_c). A step updates one parity of
 * the nodes, so two consecutive steps cover the whole string. */
enum {
    DS_STEP_IN_BAND = 1, /* some node had |omega| <= omega_c: the law's static branch (the
                            adaptive observer's switch) */
    DS_STEP_BELOW = 2    /* some node had omega <= omega_c, signed: not every node turning
                            forward above the band (the switching control mode) */
};

/* ds_string_step that also tests the flags in which (an OR of the above) and returns those
 * that hold; a test not asked for costs nothing and is not reported. */
int ds_string_step_flags(DsString *s, double omega_top, const DsInjection *inj, int which);

/* Total Coulomb torque of the string per unit friction factor: sum of r_o*F_N*dx [N*m]. */
double ds_string_coulomb_scale(const DsString *s);

/* The friction factors may change between steps (adaptive observer). */
void ds_string_set_friction(DsString *s, double mu_s, double mu_k);

/* Torque at the bit tau(t,L) [N*m] from the next step on: the boundary condition at the bit
 * (0, the default, is off bottom). Positive opposes forward rotation (the rock's resisting
 * torque, which the string transmits to the bit: in steady forward rotation the surface torque
 * is the off-bottom torque plus tau_bit). It is a given torque, not a bit-rock law: it acts
 * whatever the bit's speed. Part of the state (ds_string_state_save). */
void ds_string_set_bit_torque(DsString *s, double tau_bit);
double ds_string_bit_torque(const DsString *s);

double ds_string_dt(const DsString *s);
double ds_string_omega_c(const DsString *s);
long ds_string_steps_taken(const DsString *s);
int ds_string_n_nodes(const DsString *s);
const DsSectionGrid *ds_string_section(const DsString *s, int k);
int ds_string_n_sections(const DsString *s);

/* Surface torque tau(t,0) [N*m], held between top-node updates. */
double ds_string_tau_top(const DsString *s);
/* Incoming beta at the top node at its last update [rad/s]. */
double ds_string_beta_top(const DsString *s);

/* Speed and torque of node i from the latest values of that node. */
double ds_string_node_omega(const DsString *s, int i);
double ds_string_node_tau(const DsString *s, int i);
/* Measured depth of node i on the true (unrounded) string [m]. */
double ds_string_node_md(const DsString *s, int i);
/* Nearest node to measured depth md. */
int ds_string_node_at_md(const DsString *s, double md);

typedef struct DsStringSummary {
    double omega_bit;       /* [rad/s] */
    double min_omega;       /* signed minimum over the string [rad/s] */
    double stuck_fraction;  /* share of string length with |omega| < omega_c [-] */
} DsStringSummary;
DsStringSummary ds_string_summary(const DsString *s);
/* The bit's speed [rad/s] alone: ds_string_summary's omega_bit without its pass over the
 * string. */
double ds_string_omega_bit(const DsString *s);

/* Energy stored in the string [J]: 1/2*rho*J*omega^2 + tau^2/(2*G*J) integrated, evaluated on
 * the nodes of the latest step (each carries 2 dx of both invariants; boundaries and interfaces
 * half of that on each side). Exactly conserved by transport and lossless reflections. */
double ds_string_energy(const DsString *s);

/* Set the state directly (tests): omega and tau per node for both parities at once. */
void ds_string_set_state(DsString *s, const double *omega, const double *tau);

/* Flat copy of the dynamic state, for FMU state save/restore. */
size_t ds_string_state_size(const DsString *s);
void ds_string_state_save(const DsString *s, void *buf);
void ds_string_state_load(DsString *s, const void *buf);

#endif
