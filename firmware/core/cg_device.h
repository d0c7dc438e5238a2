/* cg_device.h - one haptic device: all firmware state in one struct (no globals), so a
 * process can run several. A port fills a cg_hal, calls cg_device_init() at power-on,
 * cg_device_current_step() from the current-loop interrupt (params current_loop_hz)
 * and cg_device_tick() from the 1 kHz interrupt.
 *
 * Motor frame convention (the plant must follow it): positive duty drives positive
 * current, positive current gives positive motor torque, which turns the motor so its
 * encoder count increases. Joint angle: theta_m = home_angle_m + motor_dir_m *
 * (count_m - count_at_homing_m) * 2 pi / (4 encoder_cpr_m ratio_m). */
#ifndef CG_DEVICE_H
#define CG_DEVICE_H

#include <stdbool.h>
#include <stdint.h>

#include "cg_contact.h"
#include "cg_current.h"
#include "cg_delta.h"
#include "cg_hal.h"
#include "cg_msgs.h" /* CG_FAULT_* bits = the DBC's FaultIndex table */
#include "cg_owner.h"
#include "cg_params.h"
#include "cg_sense_check.h"
#include "cg_state.h"
#include "cg_store.h"
#include "cg_thermal.h"
#include "cg_transport.h"

#define CG_MOTORS 6u
#define CG_TICK_HZ 1000u

/* Status flags (cg_host_status.flags; not on the bus, which has the fault bits). */
#define CG_FLAG_PARAMS_DEFAULT 0x0001u   /* store empty/corrupt/old: running on defaults */
#define CG_FLAG_NOT_CALIBRATED 0x0002u   /* parameter `calibrated` is 0: forces inhibited */
#define CG_FLAG_HOMED 0x0004u            /* encoders homed since power-on */
#define CG_FLAG_NEAR_SINGULAR 0x0008u    /* a singularity measure < 2 x its threshold */
#define CG_FLAG_OUTSIDE_SOFT 0x0010u     /* outside the soft workspace: wall force */
#define CG_FLAG_DAMPING 0x0020u          /* speed above damping_speed: braking */
#define CG_FLAG_DERATED 0x0040u          /* a motor's current limit is thermally derated */
#define CG_FLAG_FORCE_CLIPPED 0x0080u    /* force or torque clipped at its limit this tick */
#define CG_FLAG_RAMPING 0x0100u          /* force gain between 0 and 1 */
#define CG_FLAG_BRIDGES_ON 0x0200u
#define CG_FLAG_FK_VALID 0x0400u

/* Faults that put the device in state fault (latched until cleared). The others in
 * CG_FAULT_* are warnings (latched, reported, no state change) or conditions. */
#define CG_FAULTS_STOP (CG_FAULT_HEARTBEAT_TIMEOUT | CG_FAULT_OVERCURRENT | \
    CG_FAULT_OVERVELOCITY | CG_FAULT_OVERTEMPERATURE | CG_FAULT_ENCODER_IMPLAUSIBLE | \
    CG_FAULT_WORKSPACE_LIMIT | CG_FAULT_SUPPLY_UNDERVOLTAGE | CG_FAULT_SUPPLY_OVERVOLTAGE | \
    CG_FAULT_NOT_CALIBRATED | CG_FAULT_INTERNAL)
/* ... of which these cut the bridges at once (sensor or power stage not trustworthy);
 * the others ramp the force to zero within ramp_time. */
#define CG_FAULTS_HARD (CG_FAULT_OVERCURRENT | CG_FAULT_ENCODER_IMPLAUSIBLE | \
    CG_FAULT_SUPPLY_UNDERVOLTAGE | CG_FAULT_SUPPLY_OVERVOLTAGE | CG_FAULT_INTERNAL)

/* Hook the boot helper may install (firmware/boot/): called for host_boot_cmd
 * "confirm" while the application runs; returns a BootStatus value (0 = ok). "enter"
 * is handled by the core (state bootloader, then hal.reset_request(BOOTLOADER)). */
typedef struct cg_boot_hooks {
    void *ctx;
    uint8_t (*confirm)(void *ctx);
} cg_boot_hooks;

/* What the current loop shares with the tick (only inside critical sections). */
typedef struct cg_shared {
    float i_ref[CG_MOTORS];   /* A, written by the tick */
    float w_motor[CG_MOTORS]; /* motor speed rad/s for the back-EMF feed-forward */
    bool enable;              /* run the loops (bridges on) */
    float i_meas[CG_MOTORS];  /* latest samples, A */
    float i_sq_sum[CG_MOTORS];/* sum of i^2 since the tick last took it */
    float i_abs_max[CG_MOTORS];
    float raw_abs_max[CG_MOTORS]; /* largest |raw sample| (before the offset): ADC rail check */
    float i_sum[CG_MOTORS];   /* sum of i since the tick last took it (winding model) */
    float v_sum[CG_MOTORS];   /* sum of the applied voltage duty * vs */
    float duty[CG_MOTORS];
    float vs;
    uint32_t steps;
} cg_shared;

typedef struct cg_device {
    cg_hal hal;
    cg_params p;
    cg_store store;
    cg_delta delta;
    cg_boot_hooks boot;
    /* derived from p by cg_device_apply_params() */
    float rad_per_count[CG_MOTORS];   /* joint rad per count, with motor_dir */
    float motor_rad_per_count[CG_MOTORS];
    float amp_per_nm[CG_MOTORS];      /* joint torque -> motor current */
    float max_count_step[CG_MOTORS];  /* encoder plausibility per tick */
    float motor_per_joint[CG_MOTORS]; /* motor_dir x ratio: joint speed -> motor speed */
    cg_thermal_model thermal_model[CG_MOTORS]; /* the winding model per motor, for TICK_DT steps */
    float vel_alpha;
    float loop_hz;                    /* current-loop rate the port runs (fixed at init) */
    /* state machine and faults */
    uint8_t state;
    uint8_t reset_request;      /* 0, or cg_hal_reset_target pending at end of tick */
    uint8_t first_fault;        /* FaultIndex of the first latched fault, 15 = none */
    uint8_t fault_motor;        /* MotorIndex of it, 255 = none */
    uint16_t active;            /* CG_FAULT_* causes present now */
    uint16_t latched;           /* CG_FAULT_* seen since the last clear */
    uint16_t fault_count;
    uint16_t reported_active, reported_latched;
    uint32_t flags;
    bool homed;
    /* sensors */
    int32_t enc_prev[CG_MOTORS], enc_home[CG_MOTORS];
    float joint[CG_MOTORS], joint_vel[CG_MOTORS];
    float joint_step[CG_MOTORS];      /* joint angle change over the last tick (rad) */
    float pos[3], vel[3];
    float quat[4], rate[3];
    float J[9];
    cg_delta_sing sing;
    uint8_t buttons;
    /* host commands */
    float cmd_force[3], cmd_torque[3];
    uint16_t cmd_seq;
    uint32_t heard_us[2];       /* last valid message per host channel */
    bool heard[2];
    bool heard_in_forces[2];    /* ... and it came with the forces enabled */
    uint32_t host_gap_max_us;   /* longest gap between two valid messages of a channel, the first with forces on */
    uint32_t session_us[2];     /* last heartbeat of our protocol version per host channel */
    bool session[2];
    bool version_bad[2];        /* that host speaks another protocol version: ignored */
    cg_owner owner;             /* host channel that owns the forces (cg_owner.h) */
    uint8_t cmd_channel;        /* host channel of the held wrench command */
    cg_contact contact;         /* the host's local contact model (cg_contact.h) */
    /* outputs */
    float gain;                 /* force ramp 0..1 */
    float force_out[3], torque_out[3];
    float i_set[CG_MOTORS];
    float temp[CG_MOTORS];            /* modelled winding temperature, degC */
    cg_thermal thermal[CG_MOTORS];    /* its two-node model (winding + housing) */
    /* current-sensor plausibility (cg_sense_check.h) */
    cg_sense_check sense[CG_MOTORS];
    float w_tick[CG_MOTORS];          /* mean motor speed over the tick from the encoder step */
    bool w_valid[CG_MOTORS];
    uint8_t sense_bad;                /* motor whose sensor failed this tick, MOTOR_NONE */
    /* calibrating */
    uint32_t calib_ticks, still_ticks;
    /* current loops + shared block */
    cg_current_loop loop[CG_MOTORS];
    cg_shared sh;
    /* protocol endpoint */
    cg_can_transport can;
    cg_serial_transport serial;
    uint32_t now_us;
    uint32_t boot_us;
    uint32_t tick_count;
    uint16_t state_seq;
    uint8_t diag_motor;
    uint8_t rx_tick;            /* frames received in this tick */
    cg_hal_frame tx;            /* the frame being sent (one at a time: not on the stack) */
    uint8_t hb_due, diag_due;   /* periodic message pending: 1 due, 2 due and held one tick */
    uint32_t rx_bad, rx_ignored;
    /* cg_msg_table index + 1 of each function code (0: none), built at init: the same
     * answer as cg_msg_info_by_func() without its linear search on every frame */
    uint8_t msg_index[64]; /* 6-bit function codes */
} cg_device;

/* Power-on: check the HAL, load parameters from flash (defaults on any failure),
 * bridges off, state boot -> idle. node_id 0 = the stored parameter. Returns 0, or -1
 * (and asserts in debug builds) if the HAL table is incomplete. The port programs its
 * current-loop timer from d->loop_hz (= parameter current_loop_hz at power-on; a write
 * of that parameter takes effect at the next power-on). */
int cg_device_init(cg_device *d, const cg_hal *hal, uint8_t node_id);
/* A port whose current-loop rate is fixed by hardware tells the core (gains follow). */
void cg_device_set_current_loop_hz(cg_device *d, float hz);
/* One current-loop period (interrupt context). */
void cg_device_current_step(cg_device *d);
/* One 1 kHz haptic tick: bus in, sensors, FK, supervisor, forces, bus out. */
void cg_device_tick(cg_device *d);
/* Recompute everything derived from d->p (after a parameter write or load). */
void cg_device_apply_params(cg_device *d);
/* Feed a state-machine event; returns the cg_state_result (for commands). */
cg_state_result cg_device_event(cg_device *d, uint8_t ev);
/* Install the boot helper's hooks (optional). */
void cg_device_set_boot_hooks(cg_device *d, const cg_boot_hooks *h);
/* Clear latched faults in mask whose cause is gone; returns the remaining latched. */
uint16_t cg_device_clear_faults(cg_device *d, uint16_t mask);
/* Parameter write through the same rules as the protocol (CG_PARAM_*). */
int cg_device_param_write(cg_device *d, uint16_t id, uint32_t bits);
/* Whether host channel ch is heard within heartbeat_timeout / in a heartbeat session. */
bool cg_device_host_alive(const cg_device *d, uint8_t ch);
bool cg_device_host_session(const cg_device *d, uint8_t ch);
/* Whether the handle is in its calibration dock (hal.dock_read; true without a sensor). */
bool cg_device_docked(const cg_device *d);

#endif /* CG_DEVICE_H */
