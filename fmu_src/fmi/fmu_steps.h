/* A NON-STANDARD, OPTIONAL extension of this project's FMUs (FMI 2 and FMI 3 binaries alike):
 * many communication steps in one call, for importers that would otherwise pay one foreign
 * call per set, step and get (the Python harness: harness/fmu.py). It is not part of FMI; an
 * importer looks the symbol up and falls back to the standard calls when it is absent (an FMU
 * built by someone else, or by an older version of this project). Every other exported
 * symbol is an fmi2* / fmi3* function.
 *
 *   int drillstringDoSteps(void *instance, double t0, double h, size_t n,
 *                          const unsigned int in_vr[], size_t k, const double u[],
 *                          const unsigned int out_vr[], size_t m, double y[],
 *                          size_t *done, int *failed);
 *
 * instance is an fmi2Component / fmi3Instance of this binary. For i = 0 .. n-1 it makes the
 * calls an importer would make:
 *   fmi2SetReal(instance, in_vr, k, u + i*k)        (not made when k = 0)
 *   fmi2DoStep(instance, t0 + i*h, h, fmi2True)
 *   fmi2GetReal(instance, out_vr, m, y + i*m)       (not made when m = 0)
 * (FMI 3: fmi3SetFloat64, fmi3DoStep, fmi3GetFloat64 with FMI 3 value references), so the
 * statuses, the state changes and the logged messages are theirs. u is row-major n x k, y
 * row-major n x m. It stops at the first call that returns more than Warning and returns that
 * status; else the worst status seen (OK or Warning). *done (may be NULL) is the number of
 * rows of y written; *failed (may be NULL) names the call that failed: 0 none, 1 the set,
 * 2 the step, 3 the get. NULL arrays with k or m > 0 fail before any step.
 *
 * At its inner points (every step but the first and the last, on the solver's grid times)
 * the FMU computes only the outputs the loop reads, the ones of out_vr: an output that costs a
 * pass over the whole string (energy, stuck_fraction, min_omega) is skipped where no one can
 * read it. What an importer can see is unchanged: y, and every output after the call (at the
 * last point, or at the point where the loop stopped), equal the standard calls' to the bit.
 * One difference: at the inner points the finiteness check of the outputs covers those read,
 * so a non-finite output that is not read would be reported at the last point rather than at
 * its own (the solver keeps finite inputs finite, so none has been seen). */
#ifndef FMU_STEPS_H
#define FMU_STEPS_H

#include <stddef.h>

#define FMU_STEPS_SYMBOL "drillstringDoSteps"

#if defined(_WIN32)
#define FMU_STEPS_EXPORT __declspec(dllexport)
#elif defined(__GNUC__)
#define FMU_STEPS_EXPORT __attribute__((visibility("default")))
#else
#define FMU_STEPS_EXPORT
#endif

FMU_STEPS_EXPORT int drillstringDoSteps(void *instance, double t0, double h, size_t n,
                                        const unsigned int in_vr[], size_t k, const double u[],
                                        const unsigned int out_vr[], size_t m, double y[],
                                        size_t *done, int *failed);

#endif
