/* The device through its host port: every state-machine transition, every fault ->
 * state and outputs, the protocol endpoint (CAN and serial), the parameter protocol. */
#include <math.h>
#include <stdio.h>

#include "cg_test.h"
#include "fw_rig.h"

static rig R;

#define MODE(x) CINEGEN_HOST_MODE_CMD_MODE_##x##_CHOICE
#define RESULT(x) CINEGEN_DEV_CMD_STATUS_RESULT_##x##_CHOICE

static void enabled(void)
{
    rig_new(&R);
    rig_ready(&R, true);
    rig_mode(&R, MODE(ENABLE_FORCES), 0u);
    rig_run_ms(&R, 20);
}

static void test_boot_to_idle_on_blank_flash_with_defaults_and_not_calibrated(void)
{
    rig_new(&R);
    cg_host_status st = rig_status(&R);
    CHECK(st.state == CG_STATE_IDLE);
    CHECK(st.store_status == CG_STORE_EMPTY);
    CHECK((st.flags & CG_FLAG_PARAMS_DEFAULT) != 0u);
    CHECK((st.flags & CG_FLAG_NOT_CALIBRATED) != 0u);
    rig_run_ms(&R, 5);
    st = rig_status(&R);
    CHECK((st.active_faults & CG_FAULT_NOT_CALIBRATED) != 0u); /* the device says so */
    CHECK((st.active_faults & CG_FAULT_PARAM_STORE_INVALID) != 0u);
    cg_host_outputs out;
    cg_host_get_outputs(R.dev, &out);
    CHECK(!out.bridge_enable);
}

static void test_idle_calibrating_ready_after_encoders_held_still(void)
{
    rig_new(&R);
    rig_mode(&R, MODE(CALIBRATE), 0u);
    CHECK(R.cmd_result == RESULT(OK));
    CHECK(rig_status(&R).state == CG_STATE_CALIBRATING);
    rig_run_ms(&R, 150);
    CHECK(rig_status(&R).state == CG_STATE_CALIBRATING); /* 0.2 s still needed */
    rig_run_ms(&R, 60);
    cg_host_status st = rig_status(&R);
    CHECK(st.state == CG_STATE_READY);
    CHECK((st.flags & CG_FLAG_HOMED) != 0u);
    /* home angles 0: the closed-form rest height */
    double a = 0.1 + 0.1 - 0.03;
    CHECK_NEAR(st.position[2], -sqrt(0.04 - a * a), 1e-6);
}

static void test_calibrating_times_out_to_fault_when_never_still(void)
{
    rig_new(&R);
    rig_mode(&R, MODE(CALIBRATE), 0u);
    for (int k = 0; k < 5100; k++) {
        R.in.encoder[0] += (k % 2) ? 50 : -50; /* jiggling hand */
        rig_run_ms(&R, 1);
    }
    cg_host_status st = rig_status(&R);
    CHECK(st.state == CG_STATE_FAULT);
    CHECK(st.last_fault == 7u); /* FaultIndex not_calibrated */
}

static void test_ready_re_homes_on_calibrate(void)
{
    rig_new(&R);
    rig_ready(&R, true);
    CHECK(rig_status(&R).state == CG_STATE_READY);
    rig_mode(&R, MODE(CALIBRATE), 0u);
    cg_host_status st = rig_status(&R);
    CHECK(st.state == CG_STATE_CALIBRATING && (st.flags & CG_FLAG_HOMED) == 0u);
    rig_run_ms(&R, 250);
    st = rig_status(&R);
    /* homed again at the current pose, which becomes the home angles (0) */
    CHECK(st.state == CG_STATE_READY);
    CHECK_NEAR(st.joint[0], 0.0, 1e-6);
}

static void test_calibrating_back_to_idle_on_mode_idle(void)
{
    rig_new(&R);
    rig_mode(&R, MODE(CALIBRATE), 0u);
    rig_mode(&R, MODE(IDLE), 0u);
    CHECK(rig_status(&R).state == CG_STATE_IDLE);
}

static void test_enable_forces_refused_while_not_calibrated(void)
{
    rig_new(&R);
    rig_ready(&R, false);
    rig_mode(&R, MODE(ENABLE_FORCES), 0u);
    CHECK(R.cmd_result == RESULT(NOT_CALIBRATED));
    CHECK(rig_status(&R).state == CG_STATE_READY);
}

static void test_enable_forces_refused_outside_the_workspace_and_on_low_supply(void)
{
    rig_new(&R);
    cg_host_param_set(R.dev, CG_PID_CALIBRATED, 1.0f);
    rig_mode(&R, MODE(CALIBRATE), 0u);
    rig_run_ms(&R, 250); /* homed at the rest pose, z = -105 mm: above the soft workspace */
    rig_mode(&R, MODE(ENABLE_FORCES), 0u);
    CHECK(R.cmd_result == RESULT(REJECTED_STATE));
    CHECK(rig_status(&R).state == CG_STATE_READY);
    float p[3] = {0.0f, 0.0f, -0.18f};
    rig_move_to(&R, p, 50);
    R.in.supply_v = 8.0f; /* below supply_min: no latch in ready, but no enable either */
    rig_run_ms(&R, 2);
    rig_mode(&R, MODE(ENABLE_FORCES), 0u);
    CHECK(R.cmd_result == RESULT(REJECTED_STATE));
    R.in.supply_v = 24.0f;
    rig_run_ms(&R, 2);
    rig_mode(&R, MODE(ENABLE_FORCES), 0u);
    CHECK(R.cmd_result == RESULT(OK));
    CHECK(rig_status(&R).state == CG_STATE_FORCES_ENABLED);
}

static void test_enable_from_a_host_that_then_falls_silent_ends_in_heartbeat_timeout(void)
{
    /* the enable command itself is a sign of life; silence after it is not */
    rig_new(&R);
    rig_ready(&R, true);
    R.heartbeat = false;
    rig_mode(&R, MODE(ENABLE_FORCES), 0u);
    CHECK(R.cmd_result == RESULT(OK));
    CHECK(rig_status(&R).state == CG_STATE_FORCES_ENABLED);
    rig_run_ms(&R, 45);
    CHECK(rig_status(&R).state == CG_STATE_FORCES_ENABLED);
    rig_run_ms(&R, 10);
    cg_host_status st = rig_status(&R);
    CHECK(st.state == CG_STATE_FAULT && st.last_fault == 0u);
}

static void test_enable_forces_from_ready_ramps_gravity_compensation_in(void)
{
    enabled();
    cg_host_status st = rig_status(&R);
    CHECK(st.state == CG_STATE_FORCES_ENABLED);
    CHECK(st.gain == 1.0f);
    cg_host_outputs out;
    cg_host_get_outputs(R.dev, &out);
    CHECK(out.bridge_enable);
    /* with no host force, the applied force is the calibrated weight, upwards */
    CHECK_NEAR(st.force_cmd[2], R.p.moving_mass * R.p.gravity, 1e-4);
    CHECK_NEAR(st.force_cmd[0], 0.0, 1e-6);
}

static void test_current_setpoints_are_jt_of_the_force_through_kt_and_ratio(void)
{
    enabled();
    rig_wrench(&R, 1.0f, -0.5f, 0.8f);
    rig_run_ms(&R, 2);
    cg_host_status st = rig_status(&R);
    /* independent J by central differences of the FK at the reported joint angles */
    float F[3] = {1.0f, -0.5f, 0.8f + R.p.moving_mass * R.p.gravity};
    for (int m = 0; m < 3; m++) {
        float tp[3] = {st.joint[0], st.joint[1], st.joint[2]}, tm[3] = {st.joint[0], st.joint[1], st.joint[2]};
        tp[m] += 1e-3f;
        tm[m] -= 1e-3f;
        float pp[3], pm[3];
        cg_delta_fk(&R.delta, tp, pp);
        cg_delta_fk(&R.delta, tm, pm);
        double tau = 0.0;
        for (int k = 0; k < 3; k++) {
            tau += (double)F[k] * ((double)pp[k] - (double)pm[k]) / 2e-3;
        }
        double amps = tau * R.p.motor_dir[m] / (R.p.ratio[m] * R.p.kt[m]);
        CHECK_NEAR(st.current_setpoint[m], amps, 1e-3 * fabs(amps) + 1e-4);
    }
}

static void test_forces_enabled_to_ready_on_idle_ramps_to_zero_within_ramp_time(void)
{
    enabled();
    rig_mode(&R, MODE(IDLE), 0u);
    CHECK(rig_status(&R).state == CG_STATE_READY);
    int ms = 1;
    while (rig_status(&R).gain > 0.0f && ms < 50) {
        rig_run_ms(&R, 1);
        ms++;
    }
    printf("  ramp down in %d ms\n", ms);
    CHECK(ms <= (int)(R.p.ramp_time * 1000.0f) + 1);
    cg_host_outputs out;
    rig_run_ms(&R, 1);
    cg_host_get_outputs(R.dev, &out);
    CHECK(!out.bridge_enable);
}

static void test_heartbeat_timeout_ramps_force_to_zero_within_10ms(void)
{
    enabled();
    R.heartbeat = false;
    int t = 0, t_fault = -1, t_zero = -1;
    for (; t < 200; t++) {
        rig_run_ms(&R, 1);
        cg_host_status st = rig_status(&R);
        if (t_fault < 0 && st.state == CG_STATE_FAULT) t_fault = t;
        if (t_fault >= 0 && t_zero < 0) {
            bool zero = true;
            for (int m = 0; m < 6; m++) zero = zero && st.current_setpoint[m] == 0.0f;
            if (zero) t_zero = t;
        }
    }
    cg_host_status st = rig_status(&R);
    printf("  silent host: fault after %d ms, currents zero %d ms later\n", t_fault, t_zero - t_fault);
    CHECK(t_fault >= 40 && t_fault <= 60); /* 50 ms since the last heartbeat (10 ms period) */
    CHECK(t_zero >= 0 && t_zero - t_fault <= 10);
    CHECK(st.last_fault == 0u); /* FaultIndex heartbeat_timeout: the device says why */
    CHECK((R.fault.latched_faults & CG_FAULT_HEARTBEAT_TIMEOUT) != 0u);
    CHECK(R.fault.first_fault == 0u);
    cg_host_outputs out;
    cg_host_get_outputs(R.dev, &out);
    CHECK(!out.bridge_enable);
}

static void test_fault_clear_returns_to_ready_when_homed_and_cause_gone(void)
{
    enabled();
    R.heartbeat = false;
    rig_run_ms(&R, 80);
    CHECK(rig_status(&R).state == CG_STATE_FAULT);
    R.heartbeat = true;
    rig_run_ms(&R, 10);
    rig_clear(&R, 0xFFFFu);
    CHECK(R.cmd_result == RESULT(OK));
    CHECK(rig_status(&R).state == CG_STATE_READY);
    CHECK((rig_status(&R).faults & CG_FAULT_HEARTBEAT_TIMEOUT) == 0u);
}

static void test_encoder_jump_is_a_hard_fault_bridges_off_at_once_and_homing_lost(void)
{
    enabled();
    R.in.encoder[1] += 5000; /* faster than max_joint_speed allows in 1 ms */
    rig_run_ms(&R, 1);
    cg_host_status st = rig_status(&R);
    cg_host_outputs out;
    cg_host_get_outputs(R.dev, &out);
    CHECK(st.state == CG_STATE_FAULT);
    CHECK(st.last_fault == 5u); /* encoder_implausible */
    CHECK(!out.bridge_enable);
    CHECK(st.gain == 0.0f);
    CHECK((st.flags & CG_FLAG_HOMED) == 0u);
    rig_run_ms(&R, 5);
    rig_clear(&R, 0xFFFFu);
    CHECK(rig_status(&R).state == CG_STATE_IDLE); /* fault -> idle: must re-home */
}

static void test_overcurrent_measured_is_a_hard_fault(void)
{
    enabled();
    R.sense_offset[4] = 1.6f * R.p.current_peak[4]; /* a spike the ADC sees */
    rig_run_ms(&R, 1);
    cg_host_status st = rig_status(&R);
    cg_host_outputs out;
    cg_host_get_outputs(R.dev, &out);
    CHECK(st.state == CG_STATE_FAULT && st.last_fault == 1u);
    CHECK(!out.bridge_enable);
    CHECK(R.fault.fault_motor == 4u);
}

/* Independent reference: the datasheet's two-node network in double precision, RK4 at
 * 10 us (the firmware steps it with explicit Euler in float at 1 ms). */
static void thermal_reference(double i, double r25, double rwh, double rha, double tw_c,
                              double th_c, double ta, double t_end, double *tw, double *th)
{
    double x[2] = {ta, ta}, h = 1e-5;
    for (long n = 0; n < (long)(t_end / h + 0.5); n++) {
        double k[4][2], y[2];
        for (int s = 0; s < 4; s++) {
            double c = s == 0 ? 0.0 : (s == 3 ? 1.0 : 0.5);
            y[0] = x[0] + (s ? c * h * k[s - 1][0] : 0.0);
            y[1] = x[1] + (s ? c * h * k[s - 1][1] : 0.0);
            double loss = i * i * r25 * (1.0 + 0.0039 * (y[0] - 25.0));
            double qwh = (y[0] - y[1]) / rwh, qha = (y[1] - ta) / rha;
            k[s][0] = (loss - qwh) * rwh / tw_c;
            k[s][1] = (qwh - qha) * rha / th_c;
        }
        for (int j = 0; j < 2; j++) {
            x[j] += h / 6.0 * (k[0][j] + 2.0 * k[1][j] + 2.0 * k[2][j] + k[3][j]);
        }
    }
    *tw = x[0];
    *th = x[1];
}

static void torque_cmd(float tx)
{
    struct cinegen_host_wrench_torque_t t = {(int16_t)(tx * 1e4f), 0, 0, 1u};
    uint8_t b[8];
    cinegen_host_wrench_torque_pack(b, &t, sizeof b);
    rig_send(&R, CG_FUNC_HOST_WRENCH_TORQUE, b, CINEGEN_HOST_WRENCH_TORQUE_LENGTH);
}

static void test_winding_model_follows_the_two_node_network_while_the_bridges_drive(void)
{
    rig_new(&R);
    /* short time constants so that the test runs in a few hundred ticks */
    for (unsigned m = 0; m < 6; m++) {
        cg_host_param_set(R.dev, (uint16_t)(CG_PID_THERMAL_TAU + m), 0.5f);
        cg_host_param_set(R.dev, (uint16_t)(CG_PID_THERMAL_TAU_HOUSING + m), 2.0f);
    }
    rig_ready(&R, true);
    CHECK(rig_status(&R).temperature[3] == R.p.temp_ambient); /* bridges off so far: no heat */
    rig_mode(&R, MODE(ENABLE_FORCES), 0u);
    /* the joystick roll motor held at its torque limit: a constant winding current */
    for (int k = 0; k < 300; k++) {
        torque_cmd(1.0f);
        rig_run_ms(&R, 1);
    }
    cg_host_status st = rig_status(&R);
    CHECK(st.state == CG_STATE_FORCES_ENABLED);
    double i = fabs(R.i[3]);
    CHECK(i > 0.5 * R.p.current_peak[3]);
    double tw, th;
    thermal_reference(i, R.p.resistance[3], R.p.rth_winding[3], R.p.rth_housing[3], 0.5, 2.0,
                      R.p.temp_ambient, 0.301, &tw, &th);
    CHECK_NEAR(st.temperature[3], tw, 0.02 * (tw - R.p.temp_ambient));
}

static void test_a_current_read_with_the_bridges_off_is_the_sensor_and_heats_nothing(void)
{
    /* issue 18: a drifted sensor read 40 A with the bridges off and the winding model
     * latched overtemperature at 500 degC over a winding at 25 degC */
    rig_new(&R);
    /* at the tolerance (one float step inside: the tick averages ten samples) */
    R.sense_offset[0] = nextafterf(R.p.current_off_amps, 0.0f);
    rig_run_ms(&R, 300);
    cg_host_status st = rig_status(&R);
    CHECK(st.state == CG_STATE_IDLE && (st.faults & CG_FAULT_OVERCURRENT) == 0u);
    CHECK(st.temperature[0] == R.p.temp_ambient);
    R.sense_offset[0] = R.p.current_off_amps * 1.001f;  /* just above: the sensor */
    rig_run_ms(&R, 1);
    st = rig_status(&R);
    CHECK(st.state == CG_STATE_FAULT && st.last_fault == 1u && R.fault.fault_motor == 0u);
    R.sense_offset[0] = 3.0f;
    rig_run_ms(&R, 2000);
    st = rig_status(&R);
    CHECK(st.temperature[0] == R.p.temp_ambient);
    CHECK((st.faults & CG_FAULT_OVERTEMPERATURE) == 0u);
}

static void test_a_sample_at_the_adc_rail_is_a_sensor_fault(void)
{
    /* the other current checks set wide (their limits above the joystick's 2 A ADC
     * range), so that only the rail check can see it */
    rig_new(&R);
    cg_host_param_set(R.dev, CG_PID_CURRENT_FAULT_FACTOR, 5.0f);
    cg_host_param_set(R.dev, CG_PID_CURRENT_OFF_AMPS, 5.0f);
    float range = R.p.current_sense_range[3];
    R.sense_offset[3] = nextafterf(range, 0.0f); /* just inside */
    rig_run_ms(&R, 5);
    CHECK(rig_status(&R).state == CG_STATE_IDLE);
    R.sense_offset[3] = -range;                  /* the rail */
    rig_run_ms(&R, 1);
    cg_host_status st = rig_status(&R);
    CHECK(st.state == CG_STATE_FAULT && st.last_fault == 1u && R.fault.fault_motor == 3u);
}

static void test_drifting_current_sensor_is_caught_by_the_winding_model_before_harm(void)
{
    /* The loop regulates the reading, so the true current runs away as the offset grows
     * (20 A/s); the voltage it needs betrays it long before the reading itself does. */
    enabled();
    double true_max = 0.0;
    int t = 0;
    for (; t < 500 && rig_status(&R).state == CG_STATE_FORCES_ENABLED; t++) {
        R.sense_offset[0] += 0.02f;
        rig_run_ms(&R, 1);
        true_max = fmax(true_max, fabs(R.i[0]));
    }
    cg_host_status st = rig_status(&R);
    printf("  drift 20 A/s: fault after %d ms, true current peaked at %.2f A\n", t, true_max);
    CHECK(st.state == CG_STATE_FAULT && st.last_fault == 1u);
    CHECK(R.fault.fault_motor == 0u);
    CHECK(true_max < R.p.current_peak[0]);
    cg_host_outputs out;
    cg_host_get_outputs(R.dev, &out);
    CHECK(!out.bridge_enable);
}

static void test_open_winding_is_reported_as_overcurrent_on_that_motor(void)
{
    enabled();
    R.open[2] = true;
    rig_wrench(&R, 0.0f, 0.0f, 4.0f);
    rig_run_ms(&R, 100);
    cg_host_status st = rig_status(&R);
    CHECK(st.state == CG_STATE_FAULT && st.last_fault == 1u);
    CHECK(R.fault.fault_motor == 2u);
}

static void test_healthy_motors_under_fast_motion_never_trip_the_winding_model(void)
{
    enabled();
    float a[3] = {0.04f, 0.02f, -0.15f}, b[3] = {-0.04f, -0.03f, -0.21f};
    for (int k = 0; k < 5; k++) {
        rig_wrench(&R, 3.0f, -2.0f, 5.0f);
        rig_move_to(&R, a, 90); /* ~0.9 m/s */
        rig_wrench(&R, -3.0f, 2.0f, -5.0f);
        rig_move_to(&R, b, 90);
    }
    CHECK(rig_status(&R).state == CG_STATE_FORCES_ENABLED);
    CHECK((rig_status(&R).faults & CG_FAULT_OVERCURRENT) == 0u);
}

static void test_undervoltage_with_forces_enabled_is_a_hard_fault(void)
{
    enabled();
    R.in.supply_v = 5.0f;
    rig_run_ms(&R, 1);
    cg_host_status st = rig_status(&R);
    CHECK(st.state == CG_STATE_FAULT && st.last_fault == 9u);
    CHECK(st.gain == 0.0f);
}

static void test_overvoltage_faults_even_in_idle(void)
{
    rig_new(&R);
    R.in.supply_v = 40.0f;
    rig_run_ms(&R, 1);
    CHECK(rig_status(&R).state == CG_STATE_FAULT && rig_status(&R).last_fault == 10u);
}

static void test_leaving_the_workspace_pushes_back_then_faults_beyond_the_margin(void)
{
    enabled();
    float in_wall[3] = {0.0f, 0.0f, R.p.workspace_z_min - 0.005f};
    CHECK(rig_move_to(&R, in_wall, 100));
    cg_host_status st = rig_status(&R);
    CHECK(st.state == CG_STATE_FORCES_ENABLED);
    CHECK((st.flags & CG_FLAG_OUTSIDE_SOFT) != 0u);
    /* wall: k * depth upwards on top of gravity compensation */
    double expect = R.p.moving_mass * R.p.gravity + R.p.wall_stiffness * 0.005;
    CHECK_NEAR(st.force_cmd[2], expect, 0.05 * expect);
    float out[3] = {0.0f, 0.0f, R.p.workspace_z_min - R.p.workspace_margin - 0.003f};
    CHECK(rig_move_to(&R, out, 50));
    st = rig_status(&R);
    CHECK(st.state == CG_STATE_FAULT && st.last_fault == 6u);
}

static void test_overspeed_faults_and_damping_brakes_above_threshold(void)
{
    enabled();
    /* The rig moves the joints kinematically: a velocity step of 5 m/s is a back-EMF step
     * (~40 V with the RE 30 through 15:1) no real inertia allows, and the two overcurrent
     * checks rightly fire first; lift them to see the overspeed check alone. */
    cg_host_param_set(R.dev, CG_PID_CURRENT_FAULT_FACTOR, 5.0f);
    cg_host_param_set(R.dev, CG_PID_CURRENT_MODEL_VOLTS, 50.0f);
    /* 0.03 m in 20 ms = 1.5 m/s: above damping_speed (1 m/s), below overspeed */
    float a[3] = {0.03f, 0.0f, -0.18f};
    rig_move_to(&R, a, 20);
    cg_host_status st = rig_status(&R);
    CHECK((st.flags & CG_FLAG_DAMPING) != 0u);
    CHECK(st.force_cmd[0] < 0.0f); /* braking against the motion */
    CHECK(st.state == CG_STATE_FORCES_ENABLED);
    rig_run_ms(&R, 30); /* stop first: from rest, no velocity reversal */
    float b[3] = {-0.03f, 0.0f, -0.18f};
    rig_move_to(&R, b, 16); /* 3.75 m/s */
    st = rig_status(&R);
    CHECK(st.state == CG_STATE_FAULT && st.last_fault == 3u);
}

static void test_force_command_clipped_at_limit_is_a_warning_not_a_stop(void)
{
    enabled();
    rig_wrench(&R, 30.0f, 0.0f, 0.0f);
    rig_run_ms(&R, 2);
    cg_host_status st = rig_status(&R);
    double n = sqrt((double)st.force_cmd[0] * st.force_cmd[0] + (double)st.force_cmd[1] * st.force_cmd[1] +
                    (double)st.force_cmd[2] * st.force_cmd[2]);
    CHECK_NEAR(n, R.p.force_limit, 1e-3);
    CHECK(st.state == CG_STATE_FORCES_ENABLED);
    CHECK((st.faults & CG_FAULT_OVERFORCE) != 0u);
    for (int m = 0; m < 6; m++) {
        CHECK(fabsf(st.current_setpoint[m]) <= R.p.current_peak[m] + 1e-6f);
    }
}

static void test_enter_bootloader_needs_the_key_and_requests_the_reset(void)
{
    rig_new(&R);
    rig_mode(&R, MODE(ENTER_BOOTLOADER), 0x1234u);
    CHECK(R.cmd_result == RESULT(BAD_KEY));
    CHECK(rig_status(&R).state == CG_STATE_IDLE);
    rig_mode(&R, MODE(ENTER_BOOTLOADER), CG_CONFIRM_KEY);
    cg_host_status st = rig_status(&R);
    CHECK(st.state == CG_STATE_BOOTLOADER);
    CHECK(st.reset_request == 2u);
}

static void test_bootloader_refused_while_forces_enabled(void)
{
    enabled();
    rig_mode(&R, MODE(ENTER_BOOTLOADER), CG_CONFIRM_KEY);
    CHECK(R.cmd_result == RESULT(REJECTED_STATE));
    CHECK(rig_status(&R).state == CG_STATE_FORCES_ENABLED);
}

static void test_bootloader_from_ready_and_from_fault(void)
{
    rig_new(&R);
    rig_ready(&R, true);
    rig_mode(&R, MODE(ENTER_BOOTLOADER), CG_CONFIRM_KEY);
    CHECK(rig_status(&R).state == CG_STATE_BOOTLOADER);
    rig_new(&R);
    R.in.supply_v = 40.0f;
    rig_run_ms(&R, 1);
    rig_mode(&R, MODE(ENTER_BOOTLOADER), CG_CONFIRM_KEY);
    CHECK(rig_status(&R).state == CG_STATE_BOOTLOADER);
}

static void test_reset_command_requests_an_application_reset(void)
{
    rig_new(&R);
    rig_mode(&R, MODE(RESET), CG_CONFIRM_KEY);
    CHECK(rig_status(&R).reset_request == 1u);
}

static void test_fault_in_ready_and_in_calibrating(void)
{
    rig_new(&R);
    rig_ready(&R, true);
    R.in.encoder[2] += 9000;
    rig_run_ms(&R, 1);
    CHECK(rig_status(&R).state == CG_STATE_FAULT);
    rig_new(&R);
    rig_mode(&R, MODE(CALIBRATE), 0u);
    R.in.supply_v = 40.0f;
    rig_run_ms(&R, 1);
    CHECK(rig_status(&R).state == CG_STATE_FAULT);
}

static void test_parameter_protocol_write_read_types_ranges_lock_and_persist(void)
{
    rig_new(&R);
    float mass = 0.2f;
    uint32_t bits;
    memcpy(&bits, &mass, 4);
    rig_param(&R, 1u, CG_PID_MOVING_MASS, CG_PT_F32, bits);
    CHECK(R.param_status == CINEGEN_DEV_PARAM_RESP_STATUS_OK_CHOICE);
    CHECK(R.param.value_f32 == 0.2f);
    rig_param(&R, 1u, CG_PID_MOVING_MASS, CG_PT_U32, 3u);
    CHECK(R.param_status == CINEGEN_DEV_PARAM_RESP_STATUS_BAD_TYPE_CHOICE);
    float big = 50.0f;
    memcpy(&bits, &big, 4);
    rig_param(&R, 1u, CG_PID_MOVING_MASS, CG_PT_F32, bits);
    CHECK(R.param_status == CINEGEN_DEV_PARAM_RESP_STATUS_OUT_OF_RANGE_CHOICE);
    CHECK(R.param.value_f32 == 0.2f); /* unchanged */
    rig_param(&R, 0u, 9999u, CG_PT_U32, 0u);
    CHECK(R.param_status == CINEGEN_DEV_PARAM_RESP_STATUS_UNKNOWN_ID_CHOICE);
    rig_param(&R, 1u, CG_PID_CALIBRATED, CG_PT_U32, 1u);
    rig_param(&R, 2u, 0u, 0u, 0u); /* persist */
    CHECK(R.param_status == CINEGEN_DEV_PARAM_RESP_STATUS_OK_CHOICE);
    rig_power_on(&R); /* power cycle on the same flash */
    cg_host_status st = rig_status(&R);
    CHECK(st.store_status == CG_STORE_LOADED);
    CHECK((st.flags & (CG_FLAG_PARAMS_DEFAULT | CG_FLAG_NOT_CALIBRATED)) == 0u);
    float v = 0.0f;
    cg_host_param_get(R.dev, CG_PID_MOVING_MASS, &v);
    CHECK(v == 0.2f);
    /* locked while forces are on */
    rig_ready(&R, false);
    rig_mode(&R, MODE(ENABLE_FORCES), 0u);
    rig_run_ms(&R, 10);
    CHECK(rig_status(&R).state == CG_STATE_FORCES_ENABLED);
    rig_param(&R, 1u, CG_PID_MOVING_MASS, CG_PT_F32, bits);
    CHECK(R.param_status == CINEGEN_DEV_PARAM_RESP_STATUS_LOCKED_CHOICE);
}

static uint32_t read_counter(uint16_t id)
{
    rig_param(&R, 0u, id, CG_PT_F32, 0u); /* any value_type: a counter answers u32 */
    CHECK(R.param_status == CINEGEN_DEV_PARAM_RESP_STATUS_OK_CHOICE);
    CHECK(R.param.value_type == CG_PT_U32);
    CHECK(R.param.param_id == id);
    return R.param.value_u32;
}

/* The read-only counters over the protocol, against the frames this test sent (each
 * counter read is itself one received frame) and the host port's own status. */
static void test_counters_read_over_the_protocol_count_what_arrived_and_refuse_writes(void)
{
    rig_new(&R);
    R.heartbeat = false;
    uint32_t rx0 = read_counter(CG_CID_CAN_RX_FRAMES);
    uint32_t bad0 = read_counter(CG_CID_RX_BAD);
    uint32_t ign0 = read_counter(CG_CID_RX_IGNORED);
    uint32_t ticks0 = read_counter(CG_CID_TICK_COUNT);
    uint8_t junk[3] = {1, 2, 3};
    for (int k = 0; k < 5; k++) {
        rig_send(&R, CG_FUNC_HOST_MODE_CMD, junk, 3u); /* wrong length: rx_bad */
    }
    for (int k = 0; k < 7; k++) {
        (void)cg_host_can_rx(R.dev, cg_id_make(CG_FUNC_HOST_MODE_CMD, 0u, 7u), junk, 3u, false); /* node 7 */
    }
    rig_run_ms(&R, 20);
    /* counted when it arrives, before its answer: the read is in its own count */
    CHECK(read_counter(CG_CID_CAN_RX_FRAMES) - rx0 == 3u + 5u + 7u + 1u);
    CHECK(read_counter(CG_CID_RX_BAD) - bad0 == 5u);
    CHECK(read_counter(CG_CID_RX_IGNORED) - ign0 == 7u);
    /* reads 2..7 after ticks0 each ran 1 ms, and 20 ms between */
    CHECK(read_counter(CG_CID_TICK_COUNT) - ticks0 == 20u + 4u);
    CHECK(read_counter(CG_CID_SERIAL_RX_FRAMES) == 0u); /* nothing came by serial */
    cg_host_status st = rig_status(&R); /* the port's sum over both links */
    CHECK(read_counter(CG_CID_CAN_RX_FRAMES) == st.rx_frames + 1u);
    CHECK(st.refused_not_owner == read_counter(CG_CID_REFUSED_NOT_OWNER));
    /* every counter id answers, the one after the last does not */
    for (uint16_t id = CG_CID_TICK_COUNT; id < CG_CID_TICK_COUNT + CG_COUNTER_COUNT; id++) {
        (void)read_counter(id);
    }
    rig_param(&R, 0u, (uint16_t)(CG_CID_TICK_COUNT + CG_COUNTER_COUNT), CG_PT_U32, 0u);
    CHECK(R.param_status == CINEGEN_DEV_PARAM_RESP_STATUS_UNKNOWN_ID_CHOICE);
    /* a write is refused and changes nothing */
    uint32_t bad = read_counter(CG_CID_RX_BAD);
    rig_param(&R, 1u, CG_CID_RX_BAD, CG_PT_U32, 0u);
    CHECK(R.param_status == CINEGEN_DEV_PARAM_RESP_STATUS_READ_ONLY_CHOICE);
    CHECK(read_counter(CG_CID_RX_BAD) == bad);
}

/* host_gap_max_us: the longest host silence that began with the forces on, on the
 * device's clock, against the gaps this test leaves between its own frames (each is
 * handled at the tick after it was queued, so the gap is the difference of send times). */
static void test_the_longest_host_gap_in_forces_is_the_one_the_test_left(void)
{
    enabled();
    R.heartbeat = false;
    rig_heartbeat(&R, CG_PROTOCOL_VERSION);
    uint64_t t1 = R.t_us;
    rig_run_ms(&R, 30);
    rig_heartbeat(&R, CG_PROTOCOL_VERSION);
    CHECK(R.t_us - t1 == 30000u);
    rig_run_ms(&R, 1);
    CHECK(rig_status(&R).state == CG_STATE_FORCES_ENABLED);
    CHECK(read_counter(CG_CID_HOST_GAP_MAX_US) == 30000u);
    /* a silence past the heartbeat timeout: the gap ends after the forces went off */
    rig_heartbeat(&R, CG_PROTOCOL_VERSION);
    t1 = R.t_us;
    rig_run_ms(&R, 70);
    CHECK(rig_status(&R).state == CG_STATE_FAULT);
    rig_heartbeat(&R, CG_PROTOCOL_VERSION);
    uint64_t gap = R.t_us - t1;
    rig_run_ms(&R, 1);
    CHECK(read_counter(CG_CID_HOST_GAP_MAX_US) == gap);
    /* silences that begin with the forces off do not count */
    rig_run_ms(&R, 200);
    CHECK(read_counter(CG_CID_HOST_GAP_MAX_US) == gap);
}

static void test_malformed_and_foreign_frames_are_dropped_and_counted(void)
{
    rig_new(&R);
    uint8_t junk[3] = {1, 2, 3};
    rig_send(&R, CG_FUNC_HOST_MODE_CMD, junk, 3u); /* wrong length */
    (void)cg_host_can_rx(R.dev, cg_id_make(CG_FUNC_HOST_MODE_CMD, 0u, 7u), junk, 3u, false);
    rig_run_ms(&R, 1);
    cg_host_status st = rig_status(&R);
    CHECK(st.state == CG_STATE_IDLE);
    CHECK(st.rx_dropped >= 1u);
    CHECK((st.faults & CG_FAULT_BAD_COMMAND) != 0u);
}

/* The endpoint checks the frequent host messages itself (unpacked once, cg_endpoint.c
 * valid_msg) and the rest through the generated cg_msg_validate: either way a frame
 * must be dropped as bad exactly when cg_msg_validate rejects it. Seeded random
 * payloads biased to 0x00 / 0xFF (range edges), at the right length and one off. */
static void test_host_frames_are_dropped_exactly_when_cg_msg_validate_rejects_them(void)
{
    rig_new(&R);
    R.heartbeat = false;
    const cg_device *core = (const cg_device *)(const void *)R.dev; /* the port's first member */
    uint32_t seed = 12345u;
    for (size_t i = 0; i < CG_MSG_COUNT; i++) {
        const cg_msg_info_t *info = &cg_msg_table[i];
        if (info->name[0] != 'h') {
            continue; /* device messages are always bad from a host */
        }
        int accepted = 0, rejected = 0;
        for (int trial = 0; trial < 300; trial++) {
            uint8_t data[64];
            seed = seed * 1664525u + 1013904223u;
            int dl = (int)(seed >> 28) % 8; /* mostly the right length */
            uint8_t len = (uint8_t)(info->length + (dl == 0 ? -1 : (dl == 1 ? 1 : 0)));
            if (len > 64u) {
                len = info->length;
            }
            for (unsigned k = 0; k < len; k++) {
                seed = seed * 1664525u + 1013904223u;
                uint32_t r = seed >> 24;
                data[k] = r < 60u ? 0xFFu : (r < 100u ? 0u : (uint8_t)(seed >> 13));
            }
            if (trial == 0) { /* all zero: in range for every host message, so both outcomes
                                 * occur also for long frames the random bytes never fit */
                len = info->length;
                memset(data, 0, len);
            }
            uint32_t bad0 = core->rx_bad;
            CHECK(cg_host_can_rx(R.dev, cg_id_make(info->func, 0u, 1u), data, len, len > 8u) == CG_HOST_OK);
            cg_host_tick(R.dev);
            rig_drain(&R);
            bool want_bad = cg_msg_validate(info->func, data, len) != 0;
            CHECK((core->rx_bad - bad0 == 1u) == want_bad);
            CHECK(core->rx_bad - bad0 <= 1u);
            accepted += want_bad ? 0 : 1;
            rejected += want_bad ? 1 : 0;
        }
        CHECK(accepted > 0 && rejected > 0); /* both outcomes were exercised */
    }
}

static void test_host_of_another_protocol_version_is_answered_and_ignored(void)
{
    rig_new(&R);
    R.heartbeat = false;
    rig_heartbeat(&R, 99u);
    rig_run_ms(&R, 1);
    CHECK(R.cmd_result == RESULT(VERSION_MISMATCH));
    CHECK(R.cmd_detail == (int)CG_PROTOCOL_VERSION);
    rig_mode(&R, MODE(CALIBRATE), 0u);
    CHECK(rig_status(&R).state == CG_STATE_IDLE); /* ignored */
}

static void test_classic_can_stream_follows_the_dbc_cycle_times(void)
{
    enabled();
    memset(R.count, 0, sizeof R.count);
    rig_run_ms(&R, 1000);
    const uint8_t funcs[] = {CG_FUNC_DEV_POSITION, CG_FUNC_DEV_JOYSTICK, CG_FUNC_DEV_VELOCITY,
                             CG_FUNC_DEV_ANG_VELOCITY, CG_FUNC_DEV_TIMING, CG_FUNC_DEV_HEARTBEAT,
                             CG_FUNC_DEV_MOTOR_DIAG};
    for (unsigned k = 0; k < sizeof funcs; k++) {
        const cg_msg_info_t *info = cg_msg_info_by_func(funcs[k]);
        int expect = 1000 / info->cycle_ms; /* GenMsgCycleTime of the DBC */
        printf("  %-18s %4d frames in 1 s (DBC: every %u ms)\n", info->name, R.count[funcs[k]], info->cycle_ms);
        CHECK(R.count[funcs[k]] >= expect - 1 && R.count[funcs[k]] <= expect + 1);
    }
    CHECK(R.count[CG_FUNC_DEV_STATE_FD] == 0); /* classic bus: no FD frames */
    CHECK(R.hb.protocol_version == CG_PROTOCOL_VERSION && R.hb.state == CG_STATE_FORCES_ENABLED);
}

/* Two host frames in every tick (classic CAN wrench force + torque): the periodic device
 * heartbeat and motor diagnostics wait at most one tick for a quieter one, so they keep
 * their DBC rates instead of starving. */
static void two_frames_then_tick(cg_host_device *dev)
{
    struct cinegen_host_wrench_force_t f = {0, 0, 500, 1u, 0u};
    struct cinegen_host_wrench_torque_t t = {0, 0, 0, 1u};
    uint8_t b[8];
    cinegen_host_wrench_force_pack(b, &f, sizeof b);
    (void)cg_host_can_rx(dev, cg_id_make(CG_FUNC_HOST_WRENCH_FORCE, 0u, 1u), b,
                         CINEGEN_HOST_WRENCH_FORCE_LENGTH, false);
    cinegen_host_wrench_torque_pack(b, &t, sizeof b);
    (void)cg_host_can_rx(dev, cg_id_make(CG_FUNC_HOST_WRENCH_TORQUE, 0u, 1u), b,
                         CINEGEN_HOST_WRENCH_TORQUE_LENGTH, false);
    cg_host_tick(dev);
}

static void test_periodic_messages_keep_their_rate_when_every_tick_receives_two_frames(void)
{
    enabled();
    memset(R.count, 0, sizeof R.count);
    rig_tick_hook = two_frames_then_tick;
    rig_run_ms(&R, 1000);
    rig_tick_hook = NULL;
    CHECK(rig_status(&R).state == CG_STATE_FORCES_ENABLED);
    printf("  dev_heartbeat %d, dev_motor_diag %d frames in 1 s\n", R.count[CG_FUNC_DEV_HEARTBEAT],
           R.count[CG_FUNC_DEV_MOTOR_DIAG]);
    CHECK(R.count[CG_FUNC_DEV_HEARTBEAT] >= 9 && R.count[CG_FUNC_DEV_HEARTBEAT] <= 11);
    CHECK(R.count[CG_FUNC_DEV_MOTOR_DIAG] >= 99 && R.count[CG_FUNC_DEV_MOTOR_DIAG] <= 101);
}

static void test_time_sync_echoes_host_time_with_the_device_clock(void)
{
    rig_new(&R);
    rig_run_ms(&R, 123);
    struct cinegen_host_time_sync_req_t q = {777777u, 5u};
    uint8_t b[8];
    cinegen_host_time_sync_req_pack(b, &q, sizeof b);
    rig_send(&R, CG_FUNC_HOST_TIME_SYNC_REQ, b, CINEGEN_HOST_TIME_SYNC_REQ_LENGTH);
    uint64_t t_sent = R.t_us;
    rig_run_ms(&R, 1);
    CHECK(R.sync.host_time == 777777u);
    CHECK(R.sync.device_time >= (uint32_t)t_sent && R.sync.device_time <= (uint32_t)R.t_us);
}

static void test_serial_transport_carries_the_fd_state_stream(void)
{
    rig_new(&R);
    R.heartbeat = false;
    uint8_t b[8], enc[CG_FRAME_MAX_ENCODED];
    struct cinegen_host_heartbeat_t hb = {CG_PROTOCOL_VERSION, 1u, 0u};
    cinegen_host_heartbeat_pack(b, &hb, sizeof b);
    size_t n = cg_frame_encode(cg_id_make(CG_FUNC_HOST_HEARTBEAT, 0u, 1u), b,
                               CINEGEN_HOST_HEARTBEAT_LENGTH, enc, sizeof enc);
    cg_host_serial_rx(R.dev, enc, n);
    rig_run_ms(&R, 5);
    uint8_t out[4096];
    int got = cg_host_serial_tx(R.dev, out, sizeof out);
    cg_deframer_t df;
    cg_deframer_init(&df);
    int states = 0;
    for (int i = 0; i < got; i++) {
        cg_frame_t fr;
        if (cg_deframer_feed(&df, out[i], &fr) == CG_FEED_FRAME && cg_id_func(fr.id) == CG_FUNC_DEV_STATE_FD) {
            struct cinegen_dev_state_fd_t m;
            CHECK(cinegen_dev_state_fd_unpack(&m, fr.data, fr.len) == 0);
            CHECK(m.state == CG_STATE_IDLE);
            states++;
        }
    }
    CHECK(states >= 4); /* one per tick after the first frame arrived */
    CHECK(cg_deframer_dropped_total(&df) == 0u);
}

int main(void)
{
    RUN(test_boot_to_idle_on_blank_flash_with_defaults_and_not_calibrated);
    RUN(test_idle_calibrating_ready_after_encoders_held_still);
    RUN(test_calibrating_times_out_to_fault_when_never_still);
    RUN(test_calibrating_back_to_idle_on_mode_idle);
    RUN(test_ready_re_homes_on_calibrate);
    RUN(test_enable_forces_refused_while_not_calibrated);
    RUN(test_enable_forces_refused_outside_the_workspace_and_on_low_supply);
    RUN(test_enable_from_a_host_that_then_falls_silent_ends_in_heartbeat_timeout);
    RUN(test_enable_forces_from_ready_ramps_gravity_compensation_in);
    RUN(test_current_setpoints_are_jt_of_the_force_through_kt_and_ratio);
    RUN(test_forces_enabled_to_ready_on_idle_ramps_to_zero_within_ramp_time);
    RUN(test_heartbeat_timeout_ramps_force_to_zero_within_10ms);
    RUN(test_fault_clear_returns_to_ready_when_homed_and_cause_gone);
    RUN(test_encoder_jump_is_a_hard_fault_bridges_off_at_once_and_homing_lost);
    RUN(test_overcurrent_measured_is_a_hard_fault);
    RUN(test_winding_model_follows_the_two_node_network_while_the_bridges_drive);
    RUN(test_a_current_read_with_the_bridges_off_is_the_sensor_and_heats_nothing);
    RUN(test_a_sample_at_the_adc_rail_is_a_sensor_fault);
    RUN(test_drifting_current_sensor_is_caught_by_the_winding_model_before_harm);
    RUN(test_open_winding_is_reported_as_overcurrent_on_that_motor);
    RUN(test_healthy_motors_under_fast_motion_never_trip_the_winding_model);
    RUN(test_undervoltage_with_forces_enabled_is_a_hard_fault);
    RUN(test_overvoltage_faults_even_in_idle);
    RUN(test_leaving_the_workspace_pushes_back_then_faults_beyond_the_margin);
    RUN(test_overspeed_faults_and_damping_brakes_above_threshold);
    RUN(test_force_command_clipped_at_limit_is_a_warning_not_a_stop);
    RUN(test_enter_bootloader_needs_the_key_and_requests_the_reset);
    RUN(test_bootloader_refused_while_forces_enabled);
    RUN(test_bootloader_from_ready_and_from_fault);
    RUN(test_reset_command_requests_an_application_reset);
    RUN(test_fault_in_ready_and_in_calibrating);
    RUN(test_parameter_protocol_write_read_types_ranges_lock_and_persist);
    RUN(test_malformed_and_foreign_frames_are_dropped_and_counted);
    RUN(test_counters_read_over_the_protocol_count_what_arrived_and_refuse_writes);
    RUN(test_the_longest_host_gap_in_forces_is_the_one_the_test_left);
    RUN(test_host_frames_are_dropped_exactly_when_cg_msg_validate_rejects_them);
    RUN(test_host_of_another_protocol_version_is_answered_and_ignored);
    RUN(test_classic_can_stream_follows_the_dbc_cycle_times);
    RUN(test_periodic_messages_keep_their_rate_when_every_tick_receives_two_frames);
    RUN(test_time_sync_echoes_host_time_with_the_device_clock);
    RUN(test_serial_transport_carries_the_fd_state_stream);
    CG_TEST_MAIN_END();
}
