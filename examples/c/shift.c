/*
 * The paper's upshift, closed in C: the powershift controller steps against the powershift
 * plant through the C ABI, at the conditions of scenarios/upshift.toml, and prints the same
 * shift metrics as `powershift run scenarios/upshift.toml`.
 *
 * Build (from the repository root, after `cargo build -p powershift-ffi`):
 *   gcc -std=c99 -Wall -Wextra -pedantic -Werror -Iinclude examples/c/shift.c \
 *       target/debug/libpowershift.a -lm -lpthread -ldl -o shift
 */
#include "powershift.h"

#include <math.h>
#include <stdio.h>

#define CHECK(call)                                                                 \
    do {                                                                            \
        PsStatus status_ = (call);                                                  \
        if (status_ != PS_STATUS_OK) {                                              \
            fprintf(stderr, "%s failed with status %d\n", #call, (int)status_);     \
            return 1;                                                               \
        }                                                                           \
    } while (0)

/* scenarios/upshift.toml */
static const double GRADE_PERCENT = 10.0;
static const double ROLLING = 0.02;
static const double START_SPEED_M_S = 1.73;
static const double DEMAND_NM = 10000.0;
static const double SHIFT_AT_S = 0.5;
static const double PERIOD_S = 0.001;
static const double DURATION_S = 3.0;
static const double MAX_STEP_S = 0.001;
/* The simulator's pre-roll before t = 0 (powershift_sim::run::SETTLE_S). */
static const double SETTLE_S = 0.2;

int main(void) {
    PsMachine machine = ps_machine_wheel_loader_10t();
    PsCalibration cal = ps_calibration_default(machine);
    cal.gear = 1;
    cal.period_s = PERIOD_S;

    PsController *ctl = NULL;
    PsPlant *plant = NULL;
    PsShiftMetrics *metrics = NULL;
    CHECK(ps_controller_new(&cal, &ctl));
    CHECK(ps_plant_new(&machine, GRADE_PERCENT, ROLLING, START_SPEED_M_S, 1, &plant));
    CHECK(ps_shift_metrics_new(SHIFT_AT_S, 1, 2, &metrics));

    /* Pre-roll: the controller sees the speeds of the steady motion that delivers the demand,
       so its estimates have converged at t = 0. */
    double accel = 0.0;
    CHECK(ps_plant_steady_accel(plant, DEMAND_NM, &accel));
    PsMeasurement m0;
    CHECK(ps_plant_measure(plant, 0.0, &m0));
    const double r1 = machine.i_1 * machine.i_final;
    const long n_settle = lround(SETTLE_S / PERIOD_S);
    PsDemand demand = {DEMAND_NM, 0};
    PsCommand cmd = {0.0, {0.0, 0.0}, 0.0};
    PsTelemetry tel;
    for (long j = 0; j < n_settle; j++) {
        double t = -((double)(n_settle - j)) * PERIOD_S;
        double omega_v = m0.omega_v_rad_s + accel * t;
        PsMeasurement m = {t, r1 * omega_v, omega_v};
        CHECK(ps_controller_step(ctl, &m, &demand, &cmd, &tel));
    }
    PsCommand held = cmd;

    /* The run: one controller step per sample, the command held until the next one. */
    const long n = lround(DURATION_S / PERIOD_S);
    for (long k = 0; k <= n; k++) {
        double t = (double)k * PERIOD_S;
        PsMeasurement m;
        CHECK(ps_plant_measure(plant, t, &m));
        demand.drive_torque_nm = DEMAND_NM;
        demand.target_gear = t >= SHIFT_AT_S ? 2 : 0;
        CHECK(ps_controller_step(ctl, &m, &demand, &cmd, &tel));
        if (k == 0) {
            CHECK(ps_plant_start(plant, &held));
        }
        CHECK(ps_plant_apply(plant, t, &cmd));
        CHECK(ps_shift_metrics_observe(metrics, plant, t, &cmd, &tel, DEMAND_NM));
        if (k == n) {
            break;
        }
        CHECK(ps_plant_advance(plant, t, (double)(k + 1) * PERIOD_S, MAX_STEP_S));
    }

    PsShiftResult r;
    CHECK(ps_shift_metrics_result(metrics, &r));
    printf("completed %d\n", (int)r.completed);
    printf("shift_start_s %.17g\n", r.shift_start_s);
    printf("lockup_s %.17g\n", r.lockup_s);
    printf("shift_duration_s %.17g\n", r.shift_duration_s);
    printf("tracking_rms_rel %.17g\n", r.tracking_rms_rel);
    printf("tracking_max_rel %.17g\n", r.tracking_max_rel);
    printf("tracking_ise_n2m2s %.17g\n", r.tracking_ise_n2m2s);
    printf("lockup_torque_step_nm %.17g\n", r.lockup_torque_step_nm);
    printf("lockup_torque_step_predicted_nm %.17g\n", r.lockup_torque_step_predicted_nm);
    printf("friction_energy_j %.17g\n", r.friction_energy_j);
    printf("peak_jerk_m_s3 %.17g\n", r.peak_jerk_m_s3);
    printf("lock_transitions %u %u\n", r.lock_transitions[0], r.lock_transitions[1]);
    printf("slip_reversals %u\n", r.slip_reversals);
    printf("last phase %s\n", ps_phase_name(tel.phase));

    /* What the controller adapted: a TCU writes it to non-volatile memory at power-down and
       gives it back at power-up, where the estimator starts its clutch gains. */
    PsAdapted adapted;
    CHECK(ps_controller_adapted(ctl, &adapted));
    printf("adapted_gain_error_1 %.17g\n", adapted.gain_error[0]);
    printf("adapted_gain_error_2 %.17g\n", adapted.gain_error[1]);
    printf("adapted_shifts %u %u\n", adapted.shifts[0], adapted.shifts[1]);
    PsController *next = NULL;
    cal.gain_error[0] = adapted.gain_error[0];
    cal.gain_error[1] = adapted.gain_error[1];
    CHECK(ps_controller_new(&cal, &next));
    ps_controller_free(next);

    ps_shift_metrics_free(metrics);
    ps_plant_free(plant);
    ps_controller_free(ctl);
    return 0;
}
