/*
 * plugin.h - what insncount.c and insnprofile.c share: the few declarations of QEMU 7.2's
 * <qemu-plugin.h> they use (repeated here, so the plugins need only a C compiler), and the
 * parsing of their common arguments start=ADDR,stop=ADDR[,verbose=on].
 */
#ifndef PERISTALSIS_QEMU_PLUGIN_H
#define PERISTALSIS_QEMU_PLUGIN_H
#include <inttypes.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* From QEMU 7.2 include/qemu/qemu-plugin.h (QEMU_PLUGIN_VERSION 1). */
typedef uint64_t qemu_plugin_id_t;
typedef struct qemu_info_t qemu_info_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void *userdata);
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
extern void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t, qemu_plugin_vcpu_tb_trans_cb_t);
extern void qemu_plugin_register_atexit_cb(qemu_plugin_id_t, qemu_plugin_udata_cb_t, void *);
extern size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *);
extern struct qemu_plugin_insn *qemu_plugin_tb_get_insn(const struct qemu_plugin_tb *, size_t);
extern uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn *);
extern void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb *, enum qemu_plugin_op, void *, uint64_t);
extern void qemu_plugin_register_vcpu_insn_exec_inline(struct qemu_plugin_insn *, enum qemu_plugin_op, void *, uint64_t);
extern void qemu_plugin_register_vcpu_insn_exec_cb(struct qemu_plugin_insn *, qemu_plugin_vcpu_udata_cb_t,
                                                   enum qemu_plugin_cb_flags, void *);
extern void qemu_plugin_outs(const char *);


/* The marker window's arguments: start/stop addresses (Thumb bit cleared) and verbose. */
struct marker_args { uint64_t start, stop; int verbose; };

/* Parses argv into `m`; -1 (and a message naming the plugin and the arguments it takes) on
 * an unknown argument. */
static inline int parse_marker_args(const char *plugin, int argc, char **argv, struct marker_args *m)
{
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (strncmp(a, "start=", 6) == 0)
            m->start = strtoull(a + 6, NULL, 0) & ~(uint64_t)1;
        else if (strncmp(a, "stop=", 5) == 0)
            m->stop = strtoull(a + 5, NULL, 0) & ~(uint64_t)1;
        else if (strcmp(a, "verbose=on") == 0)
            m->verbose = 1;
        else {
            fprintf(stderr, "%s: unknown argument '%s' (start=ADDR stop=ADDR verbose=on)\n", plugin, a);
            return -1;
        }
    }
    return 0;
}
/* What both plugins' qemu_plugin_install does: `m` set from argv (no window without start=,
 * and nothing verbose by default), then the translation and at-exit callbacks registered;
 * -1 on a bad argument. */
static inline int install_marker_plugin(const char *plugin, qemu_plugin_id_t id, int argc, char **argv,
                                        struct marker_args *m, qemu_plugin_vcpu_tb_trans_cb_t on_translate,
                                        qemu_plugin_udata_cb_t at_exit)
{
    *m = (struct marker_args){ .start = UINT64_MAX, .stop = UINT64_MAX, .verbose = 0 };
    if (parse_marker_args(plugin, argc, argv, m) != 0)
        return -1;
    qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
    qemu_plugin_register_atexit_cb(id, at_exit, NULL);
    return 0;
}
#endif
