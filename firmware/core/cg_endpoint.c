/* cg_endpoint.c - the protocol endpoint: decodes host messages with the codec generated
 * from protocol/cinegen.dbc, turns them into commands, and publishes the device state.
 * The generated pack/unpack do the bit layout; the scaling of the 1 kHz signals is done
 * here in float (the generated _encode/_decode helpers use double, which the Cortex-M4F
 * only emulates), with the DBC's scale factors and round-half-away like --use-round. */
#include <math.h>
#include <string.h>

#include "cg_endpoint.h"
#include "cg_counters.h"
#include "cg_protocol.h"
#include "cg_q16.h"
#include "cinegen.h"

_Static_assert(CG_ID_FUNC_MASK + 1u == sizeof ((cg_device *)0)->msg_index, "one entry per func");
_Static_assert(CG_MSG_COUNT < 255u, "msg_index holds table index + 1 in a byte");
_Static_assert(CG_PT_U32 == CINEGEN_HOST_PARAM_REQ_VALUE_TYPE_U32_CHOICE, "ParamType u32");
_Static_assert(CG_PT_I32 == CINEGEN_HOST_PARAM_REQ_VALUE_TYPE_I32_CHOICE, "ParamType i32");
_Static_assert(CG_PT_F32 == CINEGEN_HOST_PARAM_REQ_VALUE_TYPE_F32_CHOICE, "ParamType f32");

static uint8_t node(const cg_device *d) { return (uint8_t)d->p.node_id; }

#define ON_CAN 1u
#define ON_SERIAL 2u
#define ON_ANY (ON_CAN | ON_SERIAL)

/* Send out (its data packed in place by the caller: no staging copy) on every
 * transport of `on` that is active (or every present one when `all`). */
static void send_frame_on(cg_device *d, cg_hal_frame *out, uint8_t func, uint8_t host, uint8_t len,
                          bool all, unsigned on)
{
    out->id = cg_id_make(func, host, node(d));
    out->len = len;
    out->fd = len > 8u;
    out->extended = false;
    cg_transport *ts[2] = {&d->can.base, &d->serial.base};
    for (unsigned i = 0; i < 2u; i++) {
        cg_transport *t = ts[i];
        if ((on & (1u << i)) == 0u || !t->present || (!all && !t->active) || (out->fd && !t->fd)) {
            continue;
        }
        (void)t->send(t, out);
    }
}

static void send_frame(cg_device *d, cg_hal_frame *out, uint8_t func, uint8_t host, uint8_t len,
                       bool all)
{
    send_frame_on(d, out, func, host, len, all, ON_ANY);
}

/* The classic-CAN state set (CgBusMode classic) goes on classic CAN only: the serial
 * link carries dev_state_fd instead, whatever the CAN transport does (issue 18). */
static void send_classic(cg_device *d, cg_hal_frame *out, uint8_t func, uint8_t len)
{
    send_frame_on(d, out, func, CG_HOST_PRIMARY, len, false, ON_CAN);
}

static void cmd_status(cg_device *d, uint8_t host, uint8_t func, uint8_t result, uint16_t detail)
{
    struct cinegen_dev_cmd_status_t m = {func, result, detail};
    cg_hal_frame *out = &d->tx; /* packed in place, sent at once */
    if (cinegen_dev_cmd_status_pack(out->data, &m, sizeof out->data) == (int)CINEGEN_DEV_CMD_STATUS_LENGTH) {
        send_frame(d, out, CG_FUNC_DEV_CMD_STATUS, host, CINEGEN_DEV_CMD_STATUS_LENGTH, false);
    }
}

static void publish_fault_report(cg_device *d)
{
    struct cinegen_dev_fault_report_t m = {d->active, d->latched, d->first_fault, d->fault_motor,
                                           d->fault_count};
    cg_hal_frame *out = &d->tx; /* packed in place, sent at once */
    if (cinegen_dev_fault_report_pack(out->data, &m, sizeof out->data) == (int)CINEGEN_DEV_FAULT_REPORT_LENGTH) {
        send_frame(d, out, CG_FUNC_DEV_FAULT_REPORT, CG_HOST_PRIMARY, CINEGEN_DEV_FAULT_REPORT_LENGTH, false);
    }
    d->reported_active = d->active;
    d->reported_latched = d->latched;
}

/* A force command (wrench, enable) of a channel that does not own the forces: counted,
 * answered not_owner (a refused stream at most every CG_OWNER_ANSWER_US). */
static void refuse_not_owner(cg_device *d, uint8_t host, uint8_t func, bool stream)
{
    if (cg_owner_refuse(&d->owner, d->now_us, stream)) {
        uint32_t n = d->owner.refused;
        cmd_status(d, host, func, CINEGEN_DEV_CMD_STATUS_RESULT_NOT_OWNER_CHOICE,
                   (uint16_t)(n > 0xFFFFu ? 0xFFFFu : n));
    }
}

static void hold_zero_command(cg_device *d)
{
    memset(d->cmd_force, 0, sizeof d->cmd_force);
    memset(d->cmd_torque, 0, sizeof d->cmd_torque);
    d->cmd_channel = CG_OWNER_NONE;
}

/* Explicit take-over (with the key): host becomes the owner; the forces of a previous
 * owner ramp out (ready) and nothing of its command is kept: the new owner enables. */
static void on_take_over(cg_device *d, uint8_t host, uint16_t key)
{
    if (key != CG_CONFIRM_KEY) {
        cmd_status(d, host, CG_FUNC_HOST_MODE_CMD, CINEGEN_DEV_CMD_STATUS_RESULT_BAD_KEY_CHOICE, d->state);
        return;
    }
    if (d->owner.channel != host) {
        if (cg_state_drives(d->state)) {
            (void)cg_device_event(d, CG_EV_CMD_IDLE);
        }
        hold_zero_command(d);
        d->owner.channel = host;
    }
    cmd_status(d, host, CG_FUNC_HOST_MODE_CMD, CINEGEN_DEV_CMD_STATUS_RESULT_OK_CHOICE, d->state);
}

static void on_mode(cg_device *d, uint8_t host, const uint8_t *data, uint8_t len)
{
    struct cinegen_host_mode_cmd_t m;
    if (cinegen_host_mode_cmd_unpack(&m, data, len) != 0) {
        return;
    }
    uint8_t ev;
    switch (m.mode) {
    case CINEGEN_HOST_MODE_CMD_MODE_TAKE_OVER_CHOICE:
        on_take_over(d, host, m.confirm_key);
        return;
    case CINEGEN_HOST_MODE_CMD_MODE_IDLE_CHOICE: ev = CG_EV_CMD_IDLE; break;
    case CINEGEN_HOST_MODE_CMD_MODE_ENABLE_FORCES_CHOICE: ev = CG_EV_CMD_ENABLE; break;
    case CINEGEN_HOST_MODE_CMD_MODE_CALIBRATE_CHOICE: ev = CG_EV_CMD_CALIBRATE; break;
    case CINEGEN_HOST_MODE_CMD_MODE_ENTER_BOOTLOADER_CHOICE: ev = CG_EV_CMD_BOOTLOADER; break;
    case CINEGEN_HOST_MODE_CMD_MODE_CALIBRATION_DRIVE_CHOICE: ev = CG_EV_CMD_CALIBRATION_DRIVE; break;
    case CINEGEN_HOST_MODE_CMD_MODE_RESET_CHOICE:
        if (m.confirm_key != CG_CONFIRM_KEY) {
            cmd_status(d, host, CG_FUNC_HOST_MODE_CMD, CINEGEN_DEV_CMD_STATUS_RESULT_BAD_KEY_CHOICE, d->state);
            return;
        }
        d->gain = 0.0f;
        d->reset_request = (uint8_t)CG_HAL_RESET_APPLICATION;
        cmd_status(d, host, CG_FUNC_HOST_MODE_CMD, CINEGEN_DEV_CMD_STATUS_RESULT_OK_CHOICE, d->state);
        return;
    default:
        cmd_status(d, host, CG_FUNC_HOST_MODE_CMD, CINEGEN_DEV_CMD_STATUS_RESULT_UNKNOWN_COMMAND_CHOICE, d->state);
        return;
    }
    if (ev == CG_EV_CMD_BOOTLOADER && m.confirm_key != CG_CONFIRM_KEY) {
        cmd_status(d, host, CG_FUNC_HOST_MODE_CMD, CINEGEN_DEV_CMD_STATUS_RESULT_BAD_KEY_CHOICE, d->state);
        return;
    }
    bool claim = ev == CG_EV_CMD_ENABLE || ev == CG_EV_CMD_CALIBRATION_DRIVE;
    if (claim && !cg_owner_allows(&d->owner, host)) {
        refuse_not_owner(d, host, CG_FUNC_HOST_MODE_CMD, false);
        return;
    }
    uint8_t owner_before = d->owner.channel;
    if (claim) {
        d->owner.channel = host; /* the guards are this host's; its silence will stop the forces */
    }
    cg_state_result r = cg_device_event(d, ev);
    if (claim && !r.changed) {
        d->owner.channel = owner_before; /* refused: nothing claimed */
    } else if (claim && d->cmd_channel != host) {
        hold_zero_command(d); /* never start from a command another channel left */
    }
    uint8_t result = CINEGEN_DEV_CMD_STATUS_RESULT_OK_CHOICE;
    if (!r.matched) {
        /* a no-op request for the state we are in already is fine (idle in ready/idle) */
        bool noop = ev == CG_EV_CMD_IDLE &&
                    (d->state == CG_STATE_IDLE || d->state == CG_STATE_READY);
        result = (uint8_t)(noop ? CINEGEN_DEV_CMD_STATUS_RESULT_OK_CHOICE
                                : CINEGEN_DEV_CMD_STATUS_RESULT_REJECTED_STATE_CHOICE);
    } else if (!r.changed && r.missing != 0u) {
        result = (uint8_t)((r.missing & CG_GUARD_CALIBRATED) != 0u
                               ? CINEGEN_DEV_CMD_STATUS_RESULT_NOT_CALIBRATED_CHOICE
                           : (r.missing & CG_GUARD_DOCKED) != 0u
                               ? CINEGEN_DEV_CMD_STATUS_RESULT_NOT_DOCKED_CHOICE
                               : CINEGEN_DEV_CMD_STATUS_RESULT_REJECTED_STATE_CHOICE);
    }
    cmd_status(d, host, CG_FUNC_HOST_MODE_CMD, result, d->state);
}

static float raw_to_f(uint32_t bits)
{
    float f;
    memcpy(&f, &bits, sizeof f);
    return f;
}

static void on_param(cg_device *d, uint8_t host, const uint8_t *data, uint8_t len)
{
    struct cinegen_host_param_req_t q;
    if (cinegen_host_param_req_unpack(&q, data, len) != 0) {
        return;
    }
    struct cinegen_dev_param_resp_t r;
    memset(&r, 0, sizeof r);
    r.op = q.op;
    r.param_id = q.param_id;
    r.value_type = q.value_type;
    uint8_t status = CINEGEN_DEV_PARAM_RESP_STATUS_OK_CHOICE;
    const cg_param_entry *e = cg_param_find(q.param_id);
    bool per_id = q.op == CINEGEN_HOST_PARAM_REQ_OP_READ_CHOICE ||
                  q.op == CINEGEN_HOST_PARAM_REQ_OP_WRITE_CHOICE;
    bool busy = cg_state_drives(d->state);
    uint32_t counter = 0u;
    bool is_counter = per_id && e == NULL && cg_counter_read(d, q.param_id, &counter) == CG_PARAM_OK;
    if (is_counter) {
        /* read-only: read answers the value as u32, a write changes nothing */
        status = q.op == CINEGEN_HOST_PARAM_REQ_OP_READ_CHOICE ? CINEGEN_DEV_PARAM_RESP_STATUS_OK_CHOICE
                                                               : CINEGEN_DEV_PARAM_RESP_STATUS_READ_ONLY_CHOICE;
        r.value_type = CG_PT_U32;
        r.value_u32 = counter;
    } else if (per_id && e == NULL) {
        status = CINEGEN_DEV_PARAM_RESP_STATUS_UNKNOWN_ID_CHOICE;
    } else if (q.op == CINEGEN_HOST_PARAM_REQ_OP_WRITE_CHOICE) {
        if (q.value_type != e->type) {
            status = CINEGEN_DEV_PARAM_RESP_STATUS_BAD_TYPE_CHOICE;
        } else {
            uint32_t bits = q.value_u32;
            if (q.value_type == CG_PT_I32) {
                memcpy(&bits, &q.value_i32, sizeof bits);
            } else if (q.value_type == CG_PT_F32) {
                memcpy(&bits, &q.value_f32, sizeof bits);
            }
            int rc = cg_device_param_write(d, q.param_id, bits);
            status = rc == CG_PARAM_OK ? CINEGEN_DEV_PARAM_RESP_STATUS_OK_CHOICE
                   : rc == CG_PARAM_EBUSY ? CINEGEN_DEV_PARAM_RESP_STATUS_LOCKED_CHOICE
                                          : CINEGEN_DEV_PARAM_RESP_STATUS_OUT_OF_RANGE_CHOICE;
        }
    } else if (q.op == CINEGEN_HOST_PARAM_REQ_OP_PERSIST_CHOICE) {
        /* a flash erase stalls the CPU for milliseconds: never with forces on */
        status = busy ? CINEGEN_DEV_PARAM_RESP_STATUS_BUSY_CHOICE
               : cg_store_save(&d->store, &d->hal, &d->p) == CG_HAL_OK
                   ? CINEGEN_DEV_PARAM_RESP_STATUS_OK_CHOICE
                   : CINEGEN_DEV_PARAM_RESP_STATUS_STORE_FAILED_CHOICE;
        if (status == CINEGEN_DEV_PARAM_RESP_STATUS_OK_CHOICE) {
            d->flags &= ~CG_FLAG_PARAMS_DEFAULT;
            d->active &= (uint16_t)~CG_FAULT_PARAM_STORE_INVALID;
        }
    } else if (q.op == CINEGEN_HOST_PARAM_REQ_OP_LOAD_DEFAULTS_CHOICE ||
               q.op == CINEGEN_HOST_PARAM_REQ_OP_RELOAD_CHOICE) {
        if (busy) {
            status = CINEGEN_DEV_PARAM_RESP_STATUS_LOCKED_CHOICE;
        } else {
            uint32_t node_keep = d->p.node_id;
            if (q.op == CINEGEN_HOST_PARAM_REQ_OP_LOAD_DEFAULTS_CHOICE) {
                cg_params_defaults(&d->p);
            } else if (cg_store_load(&d->store, &d->hal, &d->p) != CG_STORE_LOADED) {
                status = CINEGEN_DEV_PARAM_RESP_STATUS_STORE_FAILED_CHOICE;
            }
            d->p.node_id = node_keep; /* keep answering on the same id */
            cg_device_apply_params(d);
        }
    }
    /* answer with the value after the operation */
    if (e != NULL) {
        uint32_t bits = 0u;
        uint8_t type = 0u;
        (void)cg_param_get_raw(&d->p, q.param_id, &bits, &type);
        r.value_type = type;
        if (type == CG_PT_U32) {
            r.value_u32 = bits;
        } else if (type == CG_PT_I32) {
            memcpy(&r.value_i32, &bits, sizeof bits);
        } else {
            r.value_f32 = raw_to_f(bits);
        }
    }
    r.status = status;
    cg_hal_frame *out = &d->tx; /* packed in place, sent at once */
    if (cinegen_dev_param_resp_pack(out->data, &r, sizeof out->data) == (int)CINEGEN_DEV_PARAM_RESP_LENGTH) {
        send_frame(d, out, CG_FUNC_DEV_PARAM_RESP, host, CINEGEN_DEV_PARAM_RESP_LENGTH, false);
    }
}

static void on_boot(cg_device *d, uint8_t host, const uint8_t *data, uint8_t len)
{
    struct cinegen_host_boot_cmd_t q;
    if (cinegen_host_boot_cmd_unpack(&q, data, len) != 0) {
        return;
    }
    struct cinegen_dev_boot_status_t r = {q.cmd, CINEGEN_DEV_BOOT_STATUS_STATUS_BAD_STATE_CHOICE, 0u, 0u};
    if (q.cmd == CINEGEN_HOST_BOOT_CMD_CMD_ENTER_CHOICE) {
        if (q.value != CG_CONFIRM_KEY) {
            r.status = CINEGEN_DEV_BOOT_STATUS_STATUS_BAD_KEY_CHOICE;
        } else if (cg_device_event(d, CG_EV_CMD_BOOTLOADER).changed) {
            r.status = CINEGEN_DEV_BOOT_STATUS_STATUS_OK_CHOICE;
        }
    } else if (q.cmd == CINEGEN_HOST_BOOT_CMD_CMD_CONFIRM_CHOICE && d->boot.confirm != NULL) {
        r.status = q.value == CG_CONFIRM_KEY ? d->boot.confirm(d->boot.ctx)
                                             : (uint8_t)CINEGEN_DEV_BOOT_STATUS_STATUS_BAD_KEY_CHOICE;
    }
    cg_hal_frame *out = &d->tx; /* packed in place, sent at once */
    if (cinegen_dev_boot_status_pack(out->data, &r, sizeof out->data) == (int)CINEGEN_DEV_BOOT_STATUS_LENGTH) {
        send_frame(d, out, CG_FUNC_DEV_BOOT_STATUS, host, CINEGEN_DEV_BOOT_STATUS_LENGTH, false);
    }
}

/* The host messages that arrive every tick, every few ticks or every 100 ms, unpacked once. */
typedef union {
    struct cinegen_host_wrench_fd_t wrench_fd;
    struct cinegen_host_wrench_force_t wrench_force;
    struct cinegen_host_wrench_torque_t wrench_torque;
    struct cinegen_host_heartbeat_t heartbeat;
    struct cinegen_host_contact_fd_t contact_fd; /* the local model: 4 slots every few ticks */
} hot_msg;

/* cg_msg_validate(func, data, len) == 0, with the length from the table entry the
 * caller found already, and the frequent messages unpacked only once: exactly the
 * generated unpack and _is_in_range checks cg_msg_validate runs for them, leaving the
 * message in *m for the handler (cg_msg_validate would unpack it a first time just to
 * check it, and search the table again). test_transport.c checks both agree. */
/* A generated range check, skipped where cg_msgs.h says the signal's raw range is its C
 * type's (the generated function is then `return (true)`, an out-of-line call the
 * compiler cannot drop: 8 per wrench frame). codegen.py derives CG_RANGE_FULL_* from
 * the generated codec, so a range the DBC adds brings the call back. */
#define IN_RANGE(msg, MSG, sig, SIG, v) \
    (CG_RANGE_FULL_##MSG##_##SIG != 0u || cinegen_##msg##_##sig##_is_in_range(v))

static bool valid_msg(uint8_t func, const uint8_t *data, uint8_t len, uint8_t length, hot_msg *m)
{
    if (len != length) {
        return false;
    }
    switch (func) {
    case CG_FUNC_HOST_WRENCH_FD: {
        const struct cinegen_host_wrench_fd_t *w = &m->wrench_fd;
        return cinegen_host_wrench_fd_unpack(&m->wrench_fd, data, len) == 0 &&
               IN_RANGE(host_wrench_fd, HOST_WRENCH_FD, force_x, FORCE_X, w->force_x) &&
               IN_RANGE(host_wrench_fd, HOST_WRENCH_FD, force_y, FORCE_Y, w->force_y) &&
               IN_RANGE(host_wrench_fd, HOST_WRENCH_FD, force_z, FORCE_Z, w->force_z) &&
               IN_RANGE(host_wrench_fd, HOST_WRENCH_FD, torque_x, TORQUE_X, w->torque_x) &&
               IN_RANGE(host_wrench_fd, HOST_WRENCH_FD, torque_y, TORQUE_Y, w->torque_y) &&
               IN_RANGE(host_wrench_fd, HOST_WRENCH_FD, torque_z, TORQUE_Z, w->torque_z) &&
               IN_RANGE(host_wrench_fd, HOST_WRENCH_FD, seq, SEQ, w->seq) &&
               IN_RANGE(host_wrench_fd, HOST_WRENCH_FD, echo_seq, ECHO_SEQ, w->echo_seq);
    }
    case CG_FUNC_HOST_WRENCH_FORCE: {
        const struct cinegen_host_wrench_force_t *w = &m->wrench_force;
        return cinegen_host_wrench_force_unpack(&m->wrench_force, data, len) == 0 &&
               IN_RANGE(host_wrench_force, HOST_WRENCH_FORCE, force_x, FORCE_X, w->force_x) &&
               IN_RANGE(host_wrench_force, HOST_WRENCH_FORCE, force_y, FORCE_Y, w->force_y) &&
               IN_RANGE(host_wrench_force, HOST_WRENCH_FORCE, force_z, FORCE_Z, w->force_z) &&
               IN_RANGE(host_wrench_force, HOST_WRENCH_FORCE, seq, SEQ, w->seq) &&
               IN_RANGE(host_wrench_force, HOST_WRENCH_FORCE, echo_seq, ECHO_SEQ, w->echo_seq);
    }
    case CG_FUNC_HOST_WRENCH_TORQUE: {
        const struct cinegen_host_wrench_torque_t *w = &m->wrench_torque;
        return cinegen_host_wrench_torque_unpack(&m->wrench_torque, data, len) == 0 &&
               IN_RANGE(host_wrench_torque, HOST_WRENCH_TORQUE, torque_x, TORQUE_X, w->torque_x) &&
               IN_RANGE(host_wrench_torque, HOST_WRENCH_TORQUE, torque_y, TORQUE_Y, w->torque_y) &&
               IN_RANGE(host_wrench_torque, HOST_WRENCH_TORQUE, torque_z, TORQUE_Z, w->torque_z) &&
               IN_RANGE(host_wrench_torque, HOST_WRENCH_TORQUE, seq, SEQ, w->seq);
    }
    case CG_FUNC_HOST_HEARTBEAT: {
        const struct cinegen_host_heartbeat_t *h = &m->heartbeat;
        return cinegen_host_heartbeat_unpack(&m->heartbeat, data, len) == 0 &&
               IN_RANGE(host_heartbeat, HOST_HEARTBEAT, protocol_version, PROTOCOL_VERSION, h->protocol_version) &&
               IN_RANGE(host_heartbeat, HOST_HEARTBEAT, host_state, HOST_STATE, h->host_state) &&
               IN_RANGE(host_heartbeat, HOST_HEARTBEAT, uptime, UPTIME, h->uptime);
    }
    case CG_FUNC_HOST_CONTACT_FD: {
        const struct cinegen_host_contact_fd_t *c = &m->contact_fd;
        return cinegen_host_contact_fd_unpack(&m->contact_fd, data, len) == 0 &&
               IN_RANGE(host_contact_fd, HOST_CONTACT_FD, slot, SLOT, c->slot) &&
               IN_RANGE(host_contact_fd, HOST_CONTACT_FD, kind, KIND, c->kind) &&
               IN_RANGE(host_contact_fd, HOST_CONTACT_FD, seq, SEQ, c->seq) &&
               IN_RANGE(host_contact_fd, HOST_CONTACT_FD, validity, VALIDITY, c->validity) &&
               IN_RANGE(host_contact_fd, HOST_CONTACT_FD, p_x, P_X, c->p_x) &&
               IN_RANGE(host_contact_fd, HOST_CONTACT_FD, p_y, P_Y, c->p_y) &&
               IN_RANGE(host_contact_fd, HOST_CONTACT_FD, p_z, P_Z, c->p_z) &&
               IN_RANGE(host_contact_fd, HOST_CONTACT_FD, n_x, N_X, c->n_x) &&
               IN_RANGE(host_contact_fd, HOST_CONTACT_FD, n_y, N_Y, c->n_y) &&
               IN_RANGE(host_contact_fd, HOST_CONTACT_FD, n_z, N_Z, c->n_z) &&
               IN_RANGE(host_contact_fd, HOST_CONTACT_FD, radius, RADIUS, c->radius) &&
               IN_RANGE(host_contact_fd, HOST_CONTACT_FD, stiffness, STIFFNESS, c->stiffness) &&
               IN_RANGE(host_contact_fd, HOST_CONTACT_FD, damping, DAMPING, c->damping);
    }
    default:
        return cg_msg_validate(func, data, len) == 0; /* rare: their handlers unpack */
    }
}

/* The local contact model (cg_contact.h): the frames scaled here in float, like the
 * wrench; the generated unpack does the layout, and the range checks were made by
 * valid_msg (host_contact_fd, unpacked there once into *hot) or cg_msg_validate (the
 * three classic-CAN parts). */
static void on_contact(cg_device *d, uint8_t func, const uint8_t *data, uint8_t len, const hot_msg *hot)
{
    cg_contact_prim v;
    const float unit = 1.0f / 32768.0f;
    if (func != CG_FUNC_HOST_CONTACT_FD) {
        memset(&v, 0, sizeof v); /* a classic-CAN part sets some fields only */
    }
    switch (func) {
    case CG_FUNC_HOST_CONTACT_FD: { /* unpacked (once) by valid_msg; every field set */
        const struct cinegen_host_contact_fd_t *m = &hot->contact_fd;
        v.rx_us = 0u; /* cg_contact_set stamps it and derives valid_us */
        v.valid_us = 0u;
        v.kind = m->kind;
        v.p[0] = (float)m->p_x * 1e-5f;
        v.p[1] = (float)m->p_y * 1e-5f;
        v.p[2] = (float)m->p_z * 1e-5f;
        v.n[0] = (float)m->n_x * unit;
        v.n[1] = (float)m->n_y * unit;
        v.n[2] = (float)m->n_z * unit;
        v.radius = (float)m->radius * 1e-5f;
        v.k = (float)m->stiffness;
        v.b = (float)m->damping * 0.01f;
        v.validity = (float)m->validity * 0.001f;
        (void)cg_contact_set(&d->contact, m->slot, &v, d->now_us);
        break;
    }
    case CG_FUNC_HOST_CONTACT_POINT: {
        struct cinegen_host_contact_point_t m;
        (void)cinegen_host_contact_point_unpack(&m, data, len);
        v.p[0] = (float)m.p_x * 1e-5f;
        v.p[1] = (float)m.p_y * 1e-5f;
        v.p[2] = (float)m.p_z * 1e-5f;
        cg_contact_stage_part(&d->contact, m.slot, m.seq, CG_CONTACT_PART_POINT, &v, d->now_us);
        break;
    }
    case CG_FUNC_HOST_CONTACT_SHAPE: {
        struct cinegen_host_contact_shape_t m;
        memset(&m, 0, sizeof m); /* unpack sets only the signals of the selected kind */
        (void)cinegen_host_contact_shape_unpack(&m, data, len);
        v.kind = m.kind;
        v.n[0] = (float)m.n_x * unit;
        v.n[1] = (float)m.n_y * unit;
        v.n[2] = (float)m.n_z * unit;
        v.radius = (float)m.radius * 1e-5f;
        cg_contact_stage_part(&d->contact, m.slot, m.seq, CG_CONTACT_PART_SHAPE, &v, d->now_us);
        break;
    }
    default: { /* CG_FUNC_HOST_CONTACT_LAW */
        struct cinegen_host_contact_law_t m;
        (void)cinegen_host_contact_law_unpack(&m, data, len);
        v.k = (float)m.stiffness;
        v.b = (float)m.damping * 0.01f;
        v.validity = (float)m.validity * 0.001f;
        cg_contact_stage_part(&d->contact, m.slot, m.seq, CG_CONTACT_PART_LAW, &v, d->now_us);
        break;
    }
    }
}

static void handle(cg_device *d, cg_transport *t, const cg_hal_frame *f)
{
    uint16_t id = (uint16_t)f->id;
    uint8_t func = cg_id_func(id), host = cg_id_host(id), to = cg_id_node(id);
    if (to != CG_NODE_BROADCAST && to != node(d)) {
        d->rx_ignored++; /* another device's frame */
        return;
    }
    const cg_msg_info_t *info = d->msg_index[func] != 0u ? &cg_msg_table[d->msg_index[func] - 1u] : NULL;
    hot_msg msg;
    if (info == NULL || /* unknown or a device message (no index entry), or malformed */
        !valid_msg(func, f->data, f->len, info->length, &msg)) {
        d->rx_bad++;
        d->latched |= CG_FAULT_BAD_COMMAND; /* a warning: counted and reported */
        return;
    }
    t->active = true;
    if (f->fd) {
        /* a valid CINEGEN frame in FD format: an FD host is on this bus, so the FD set goes
         * out there. Only a valid one: a stray FD frame must not silence classic hosts. */
        t->fd = true;
    }
    if (func == CG_FUNC_HOST_HEARTBEAT) {
        /* hosts of CG_PROTOCOL_VERSION_MIN and later are served (they send no newer message) */
        d->version_bad[host] = msg.heartbeat.protocol_version < CG_PROTOCOL_VERSION_MIN ||
                               msg.heartbeat.protocol_version > CG_PROTOCOL_VERSION;
        if (d->version_bad[host]) {
            d->latched |= CG_FAULT_VERSION_MISMATCH;
            cmd_status(d, host, func, CINEGEN_DEV_CMD_STATUS_RESULT_VERSION_MISMATCH_CHOICE,
                       CG_PROTOCOL_VERSION);
            return;
        }
        d->session[host] = true; /* a heartbeat of our version: a session (calibration_drive) */
        d->session_us[host] = d->now_us;
    }
    if (d->version_bad[host]) {
        d->rx_ignored++; /* nothing but heartbeats from a host of another version */
        return;
    }
    if (d->heard_in_forces[host]) {
        /* the host's silence as the heartbeat timeout sees it, if it began with forces on
         * (the gap that tripped the timeout ends after the forces went off) */
        uint32_t gap = d->now_us - d->heard_us[host];
        if (gap > d->host_gap_max_us) {
            d->host_gap_max_us = gap;
        }
    }
    d->heard_in_forces[host] = d->state == CG_STATE_FORCES_ENABLED;
    d->heard[host] = true;
    d->heard_us[host] = d->now_us;
    bool wrench = func == CG_FUNC_HOST_WRENCH_FORCE || func == CG_FUNC_HOST_WRENCH_TORQUE ||
                  func == CG_FUNC_HOST_WRENCH_FD;
    bool model = func == CG_FUNC_HOST_CONTACT_FD || func == CG_FUNC_HOST_CONTACT_POINT ||
                 func == CG_FUNC_HOST_CONTACT_SHAPE || func == CG_FUNC_HOST_CONTACT_LAW;
    if (wrench || model) {
        if (!cg_owner_allows(&d->owner, host)) {
            refuse_not_owner(d, host, func, true);
            return;
        }
    }
    if (wrench) {
        d->cmd_channel = host;
    }
    if (model) {
        on_contact(d, func, f->data, f->len, &msg);
        return;
    }
    switch (func) {
    case CG_FUNC_HOST_WRENCH_FORCE: {
        const struct cinegen_host_wrench_force_t *w = &msg.wrench_force;
        d->cmd_force[0] = (float)w->force_x * 0.001f;
        d->cmd_force[1] = (float)w->force_y * 0.001f;
        d->cmd_force[2] = (float)w->force_z * 0.001f;
        d->cmd_seq = w->seq;
        break;
    }
    case CG_FUNC_HOST_WRENCH_TORQUE: {
        const struct cinegen_host_wrench_torque_t *w = &msg.wrench_torque;
        d->cmd_torque[0] = (float)w->torque_x * 0.0001f;
        d->cmd_torque[1] = (float)w->torque_y * 0.0001f;
        d->cmd_torque[2] = (float)w->torque_z * 0.0001f;
        break;
    }
    case CG_FUNC_HOST_WRENCH_FD: {
        const struct cinegen_host_wrench_fd_t *w = &msg.wrench_fd;
        d->cmd_force[0] = (float)w->force_x * 0.001f;
        d->cmd_force[1] = (float)w->force_y * 0.001f;
        d->cmd_force[2] = (float)w->force_z * 0.001f;
        d->cmd_torque[0] = (float)w->torque_x * 0.0001f;
        d->cmd_torque[1] = (float)w->torque_y * 0.0001f;
        d->cmd_torque[2] = (float)w->torque_z * 0.0001f;
        d->cmd_seq = w->seq;
        break;
    }
    case CG_FUNC_HOST_MODE_CMD:
        on_mode(d, host, f->data, f->len);
        break;
    case CG_FUNC_HOST_FAULT_CLEAR: {
        struct cinegen_host_fault_clear_t m;
        (void)cinegen_host_fault_clear_unpack(&m, f->data, f->len);
        uint16_t left = cg_device_clear_faults(d, m.clear_mask);
        cmd_status(d, host, func,
                   (uint8_t)(left == 0u ? CINEGEN_DEV_CMD_STATUS_RESULT_OK_CHOICE
                                        : CINEGEN_DEV_CMD_STATUS_RESULT_REJECTED_STATE_CHOICE),
                   left);
        publish_fault_report(d);
        break;
    }
    case CG_FUNC_HOST_TIME_SYNC_REQ: {
        struct cinegen_host_time_sync_req_t m;
        (void)cinegen_host_time_sync_req_unpack(&m, f->data, f->len);
        struct cinegen_dev_time_sync_resp_t r = {m.host_time, d->hal.time_us(d->hal.ctx)};
        cg_hal_frame *out = &d->tx; /* packed in place, sent at once */
        if (cinegen_dev_time_sync_resp_pack(out->data, &r, sizeof out->data) == (int)CINEGEN_DEV_TIME_SYNC_RESP_LENGTH) {
            send_frame(d, out, CG_FUNC_DEV_TIME_SYNC_RESP, host, CINEGEN_DEV_TIME_SYNC_RESP_LENGTH, false);
        }
        break;
    }
    case CG_FUNC_HOST_PARAM_REQ:
        on_param(d, host, f->data, f->len);
        break;
    case CG_FUNC_HOST_BOOT_CMD:
        on_boot(d, host, f->data, f->len);
        break;
    default:
        break; /* heartbeat (handled above), boot data: the bootloader's */
    }
}

void cg_endpoint_init(cg_device *d)
{
    cg_can_transport_init(&d->can, &d->hal);
    cg_serial_transport_init(&d->serial, &d->hal);
    memset(d->msg_index, 0, sizeof d->msg_index);
    for (size_t i = CG_MSG_COUNT; i-- > 0u;) { /* downwards: the first entry of a func wins */
        d->msg_index[cg_msg_table[i].func & CG_ID_FUNC_MASK] = (uint8_t)(i + 1u);
    }
    for (size_t f = 0; f < sizeof d->msg_index; f++) { /* a device message is never received */
        if (d->msg_index[f] != 0u && cg_msg_table[d->msg_index[f] - 1u].name[0] == 'd') {
            d->msg_index[f] = 0u;
        }
    }
}

void cg_endpoint_poll(cg_device *d)
{
    cg_transport *ts[2] = {&d->can.base, &d->serial.base};
    unsigned n = 0;
    for (unsigned i = 0; i < 2u; i++) {
        cg_transport *t = ts[i];
        cg_hal_frame f;
        /* bounded: a flood cannot starve the haptic loop */
        for (unsigned k = 0; t->present && k < 32u && t->recv(t, &f) == 1; k++) {
            handle(d, t, &f);
            n++;
        }
    }
    d->rx_tick = (uint8_t)n;
}

/* Whether a periodic low-priority message that is *due goes out in this tick: it waits
 * one tick (and no more) when this tick has already received more than one frame, so
 * that the cost of a second received frame (a 10 Hz host heartbeat beside the 1 kHz
 * wrench) and of a periodic message do not stack in one tick; the rates stay. */
static bool send_due(const cg_device *d, uint8_t *due)
{
    if (*due == 0u) {
        return false;
    }
    if (d->rx_tick > 1u && *due == 1u) {
        *due = 2u;
        return false;
    }
    *due = 0u;
    return true;
}

static void publish_state(cg_device *d)
{
    uint32_t ts = d->now_us;
    uint8_t state4 = d->state;
    bool fd = (d->can.base.present && d->can.base.active && d->can.base.fd) ||
              (d->serial.base.present && d->serial.base.active);
    bool classic = d->can.base.present && d->can.base.active && !d->can.base.fd;
    if (fd) {
        struct cinegen_dev_state_fd_t m;
        m.pos_x = cg_q16(d->pos[0], 1e5f);
        m.pos_y = cg_q16(d->pos[1], 1e5f);
        m.pos_z = cg_q16(d->pos[2], 1e5f);
        m.joy_roll = cg_q16(d->joint[3], 1e4f);
        m.joy_pitch = cg_q16(d->joint[4], 1e4f);
        m.joy_yaw = cg_q16(d->joint[5], 1e4f);
        m.vel_x = cg_q16(d->vel[0], 1e4f);
        m.vel_y = cg_q16(d->vel[1], 1e4f);
        m.vel_z = cg_q16(d->vel[2], 1e4f);
        m.joy_roll_rate = cg_q16(d->joint_vel[3], 1e3f); /* joystick joint rates */
        m.joy_pitch_rate = cg_q16(d->joint_vel[4], 1e3f);
        m.joy_yaw_rate = cg_q16(d->joint_vel[5], 1e3f);
        m.state = state4;
        m.buttons = (uint8_t)(d->buttons & 0x0Fu);
        m.active_faults = d->active;
        m.seq = d->state_seq;
        m.wrench_seq = d->cmd_seq;
        m.timestamp = ts;
        m.applied_force_x = cg_q16(d->gain * d->force_out[0], 1e3f);
        m.applied_force_y = cg_q16(d->gain * d->force_out[1], 1e3f);
        m.applied_force_z = cg_q16(d->gain * d->force_out[2], 1e3f);
        m.applied_torque_x = cg_q16(d->gain * d->torque_out[0], 1e4f);
        m.applied_torque_y = cg_q16(d->gain * d->torque_out[1], 1e4f);
        m.applied_torque_z = cg_q16(d->gain * d->torque_out[2], 1e4f);
        cg_hal_frame *out = &d->tx; /* packed in place, sent at once */
        if (cinegen_dev_state_fd_pack(out->data, &m, sizeof out->data) == (int)CINEGEN_DEV_STATE_FD_LENGTH) {
            send_frame(d, out, CG_FUNC_DEV_STATE_FD, CG_HOST_PRIMARY, CINEGEN_DEV_STATE_FD_LENGTH, false);
        }
    }
    if (classic) {
        cg_hal_frame *out = &d->tx; /* packed in place, sent at once */
        struct cinegen_dev_position_t p = {cg_q16(d->pos[0], 1e5f), cg_q16(d->pos[1], 1e5f),
                                           cg_q16(d->pos[2], 1e5f), d->state_seq};
        if (cinegen_dev_position_pack(out->data, &p, sizeof out->data) == CINEGEN_DEV_POSITION_LENGTH) {
            send_classic(d, out, CG_FUNC_DEV_POSITION, CINEGEN_DEV_POSITION_LENGTH);
        }
        struct cinegen_dev_joystick_t j = {cg_q16(d->joint[3], 1e4f), cg_q16(d->joint[4], 1e4f),
                                           cg_q16(d->joint[5], 1e4f), state4,
                                           (uint8_t)(d->buttons & 0x0Fu), (uint8_t)d->state_seq};
        if (cinegen_dev_joystick_pack(out->data, &j, sizeof out->data) == CINEGEN_DEV_JOYSTICK_LENGTH) {
            send_classic(d, out, CG_FUNC_DEV_JOYSTICK, CINEGEN_DEV_JOYSTICK_LENGTH);
        }
        if (d->tick_count % 20u == 0u) {
            struct cinegen_dev_velocity_t v = {cg_q16(d->vel[0], 1e4f), cg_q16(d->vel[1], 1e4f),
                                               cg_q16(d->vel[2], 1e4f), d->state_seq};
            if (cinegen_dev_velocity_pack(out->data, &v, sizeof out->data) == CINEGEN_DEV_VELOCITY_LENGTH) {
                send_classic(d, out, CG_FUNC_DEV_VELOCITY, CINEGEN_DEV_VELOCITY_LENGTH);
            }
            struct cinegen_dev_ang_velocity_t a = {cg_q16(d->joint_vel[3], 1e3f), cg_q16(d->joint_vel[4], 1e3f),
                                                   cg_q16(d->joint_vel[5], 1e3f), d->state_seq};
            if (cinegen_dev_ang_velocity_pack(out->data, &a, sizeof out->data) == CINEGEN_DEV_ANG_VELOCITY_LENGTH) {
                send_classic(d, out, CG_FUNC_DEV_ANG_VELOCITY, CINEGEN_DEV_ANG_VELOCITY_LENGTH);
            }
        }
        if (d->tick_count % 10u == 0u) {
            struct cinegen_dev_timing_t t = {ts, d->state_seq, (uint8_t)d->cmd_seq};
            if (cinegen_dev_timing_pack(out->data, &t, sizeof out->data) == CINEGEN_DEV_TIMING_LENGTH) {
                send_classic(d, out, CG_FUNC_DEV_TIMING, CINEGEN_DEV_TIMING_LENGTH);
            }
        }
    }
}

void cg_endpoint_publish(cg_device *d)
{
    publish_state(d);
    d->state_seq++;
    uint32_t t100 = d->tick_count % 100u; /* one division for the periodic messages */
    uint32_t t10 = t100 % 10u;            /* = tick_count % 10 (10 divides 100) */
    if (t100 == 1u) { /* 10 Hz, first one right after boot */
        d->hb_due = 1u;
    }
    if (send_due(d, &d->hb_due)) {
        struct cinegen_dev_heartbeat_t hb = {CG_PROTOCOL_VERSION, d->state, d->active,
                                             (uint32_t)(d->now_us - d->boot_us) / 1000u};
        cg_hal_frame *out = &d->tx; /* packed in place, sent at once */
        if (cinegen_dev_heartbeat_pack(out->data, &hb, sizeof out->data) == (int)CINEGEN_DEV_HEARTBEAT_LENGTH) {
            send_frame(d, out, CG_FUNC_DEV_HEARTBEAT, CG_HOST_PRIMARY, CINEGEN_DEV_HEARTBEAT_LENGTH, true);
        }
    }
    /* at once when a fault latches; a flickering active bit (e.g. overforce while a
     * command is clipped on and off) at most every 10 ms; every 100 ms while any is set */
    bool newly_latched = (d->latched & (uint16_t)~d->reported_latched) != 0u;
    bool changed = d->active != d->reported_active || d->latched != d->reported_latched;
    if (newly_latched || (changed && t10 == 0u) ||
        ((d->active | d->latched) != 0u && t100 == 50u)) {
        publish_fault_report(d);
    }
    if (t10 == 5u) { /* motor diagnostics, 100 Hz round robin */
        d->diag_due = 1u;
    }
    if (send_due(d, &d->diag_due)) {
        unsigned m = d->diag_motor;
        d->diag_motor = (uint8_t)((m + 1u) % CG_MOTORS);
        float level = 100.0f * (d->temp[m] - d->p.temp_ambient) / (d->p.temp_max - d->p.temp_ambient);
        level = level < 0.0f ? 0.0f : (level > 127.5f ? 127.5f : level);
        struct cinegen_dev_motor_diag_t md = {(uint8_t)m, cg_q16(d->sh.i_meas[m], 1e3f),
                                              cg_q16(d->temp[m], 100.0f), (uint8_t)cg_q16(level, 2.0f) /* = roundf, no libm */,
                                              cg_q16(d->sh.duty[m], 1e4f)};
        if (md.duty > 10000) {
            md.duty = 10000;
        } else if (md.duty < -10000) {
            md.duty = -10000;
        }
        cg_hal_frame *out = &d->tx; /* packed in place, sent at once */
        if (cinegen_dev_motor_diag_pack(out->data, &md, sizeof out->data) == (int)CINEGEN_DEV_MOTOR_DIAG_LENGTH) {
            send_frame(d, out, CG_FUNC_DEV_MOTOR_DIAG, CG_HOST_PRIMARY, CINEGEN_DEV_MOTOR_DIAG_LENGTH, false);
        }
    }
}

void cg_endpoint_flush(cg_device *d)
{
    if (d->serial.base.present) {
        cg_serial_transport_flush(&d->serial);
    }
}
