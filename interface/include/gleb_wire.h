/* gleb participant protocol, version 6: the message header every gleb service carries.
 *
 * The source of truth for implementers in C, C++, Fortran (bind(C)) and Python (ctypes).
 * It mirrors `interface::wire::Header` in Rust; `cargo test -p interface --test c_header`
 * compiles a program against this file and checks every size and offset against the Rust
 * layout. See docs/protocol.md for what each field means in each message.
 *
 * iceoryx2 (0.10) services: publish-subscribe, payload a slice of `double` (type name "f64"),
 * user header `GlebHeader` (type name GLEB_HEADER_TYPE_NAME, size 2264, alignment 8).
 * Every multi-byte value is in the machine's native byte order (both processes share memory).
 */
#ifndef GLEB_WIRE_H
#define GLEB_WIRE_H

#include <stdint.h>

#define GLEB_PROTOCOL_VERSION 6u
#define GLEB_HEADER_TYPE_NAME "gleb.wire.Header.v6"
#define GLEB_PAYLOAD_TYPE_NAME "f64"
#define GLEB_HEADER_SIZE 2264u
#define GLEB_TEXT_CAPACITY 2048u
#define GLEB_MAX_ROUTES 4u
/* Handshake reply `vertices`: the participant adopts its partner's vertex count. */
#define GLEB_ADOPT_VERTICES 0xFFFFFFFFu
/* Handshake reply `capabilities`: takes routed inputs (accepts CONNECT). */
#define GLEB_CAPABILITY_ROUTES 1u
/* Handles GLEB_KIND_MARK and GLEB_KIND_ROLLBACK (the implicit scheme and step rejection). */
#define GLEB_CAPABILITY_MARK 2u
/* Mark slots (a Mark/Rollback command's arg): 0 and 1. */
#define GLEB_MARK_SLOTS 2u

/* Message kinds (`GlebHeader.kind`). */
enum {
    GLEB_KIND_HANDSHAKE = 1,
    GLEB_KIND_INITIALIZE = 2,
    GLEB_KIND_ADVANCE = 3,
    GLEB_KIND_SAMPLE = 4,
    GLEB_KIND_SAVE = 5,
    GLEB_KIND_RESTORE = 6,
    GLEB_KIND_FRAME = 7,
    GLEB_KIND_TERMINATE = 8,
    GLEB_KIND_CONNECT = 9,
    GLEB_KIND_MARK = 10,
    GLEB_KIND_ROLLBACK = 11,
    GLEB_KIND_OK = 100,
    GLEB_KIND_DISCARD = 101,
    GLEB_KIND_ERROR = 102
};

/* Field bits (`inputs`, `outputs`, `GlebRoute.input`, `GlebRoute.source`). In a payload the
 * fields present come in this order, each as `vertices` pairs (x, y) of doubles. */
enum {
    GLEB_FIELD_POSITION = 1u << 0,
    GLEB_FIELD_VELOCITY = 1u << 1,
    GLEB_FIELD_WINDOW_START = 1u << 2,
    GLEB_FIELD_WINDOW_END = 1u << 3,
    GLEB_FIELD_FORCE = 1u << 4
};

/* An input a command does not carry: take it from the partner's reply to command `seq`. */
typedef struct GlebRoute {
    uint32_t input;       /*  0: field bit of the input                                  */
    uint32_t source;      /*  4: field bit in the partner's reply                        */
    uint32_t extrapolate; /*  8: 1: position + dt * velocity of that reply; 0: a copy   */
    uint32_t reserved;    /* 12: zero                                                    */
    uint64_t seq;         /* 16: the partner's command whose reply holds the source      */
} GlebRoute;              /* size 24, alignment 8 */

typedef struct GlebHeader {
    uint32_t protocol;            /*    0: GLEB_PROTOCOL_VERSION                        */
    uint32_t kind;                /*    4: GLEB_KIND_*                                  */
    uint64_t seq;                 /*    8: command number; a reply repeats it           */
    double t;                     /*   16: start of the step, s                         */
    double dt;                    /*   24: step size, s                                 */
    uint32_t inputs;              /*   32: fields in a command's payload (handshake
                                             reply: fields needed)                        */
    uint32_t outputs;             /*   36: fields asked for / in the reply (handshake
                                             reply: fields provided)                      */
    uint32_t vertices;            /*   40: vertices per field (handshake reply: own
                                             count or GLEB_ADOPT_VERTICES)                */
    uint32_t observables;         /*   44: observables after the fields of a reply      */
    uint64_t arg;                 /*   48: INITIALIZE: vertices; FRAME: frame index;
                                             handshake reply: protocol version            */
    uint64_t compute_ns;          /*   56: reply: time spent in the call                */
    uint64_t sent_ns;             /*   64: publish time, ns since the Unix epoch        */
    uint64_t command_latency_ns;  /*   72: reply: how long the command took to arrive   */
    uint64_t input_wait_ns;       /*   80: reply: waiting for routed inputs             */
    uint64_t idle_ns;             /*   88: reply: idle before this command              */
    uint64_t source_id;           /*   96: handshake reply: source hash, 0 = none       */
    GlebRoute routes[4];          /*  104: the first `route_count` are in use           */
    uint32_t route_count;         /*  200                                               */
    uint32_t text_len;            /*  204: bytes of `text` in use                       */
    uint32_t capabilities;        /*  208: handshake reply: GLEB_CAPABILITY_*           */
    uint32_t secret;              /*  212: the run's secret (env GLEB_RUN_SECRET, hex);
                                             every message carries it, refuse one without */
    uint8_t text[2048];           /*  216: UTF-8, not NUL-terminated                    */
} GlebHeader;                     /* size 2264, alignment 8 */

#if defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L
_Static_assert(sizeof(GlebRoute) == 24, "GlebRoute is 24 bytes");
_Static_assert(sizeof(GlebHeader) == GLEB_HEADER_SIZE, "GlebHeader is 2264 bytes");
_Static_assert(_Alignof(GlebHeader) == 8, "GlebHeader is 8-byte aligned");
#endif

#endif /* GLEB_WIRE_H */
