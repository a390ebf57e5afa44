/*
 * insncount.c - QEMU TCG plugin (plugin API version 1, QEMU 7.2) that counts executed guest
 * instructions between two marker addresses, for `peristalsis pil` (hil/src/pil.rs).
 *
 *   qemu-system-arm ... -plugin insncount.so,start=ADDR,stop=ADDR[,verbose=on] -d plugin -D LOG
 *
 * start/stop: addresses of the first instruction of the firmware's insn_mark_start and
 * insn_mark_stop functions (hil/firmware/src/lib.rs), Thumb bit ignored. A window opens when
 * the start instruction executes and closes when the stop instruction executes; its count is
 * every instruction executed in between (start inclusive, stop exclusive). With verbose=on each
 * window is printed as it closes: "insncount: window INDEX COUNT". At exit:
 * "insncount: total N" and "insncount: windows N sum S min A max B".
 * One vCPU (Cortex-M). Built by scripts/firmware-setup.sh; needs only a C compiler, since the
 * few declarations of <qemu-plugin.h> it uses are repeated in plugin.h.
 */
#include "plugin.h"

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

static struct {
    uint64_t executed;             /* instructions executed so far */
    struct marker_args marks;      /* the window's start/stop addresses, verbose */
    uint64_t opened_at;            /* `executed` when the open window started */
    int open;
    uint64_t n, sum, min, max;     /* closed windows */
} st = { .marks = { .start = UINT64_MAX, .stop = UINT64_MAX }, .min = UINT64_MAX };

static void window_open(unsigned int vcpu, void *udata)
{
    (void)vcpu; (void)udata;
    st.opened_at = st.executed;
    st.open = 1;
}

static void window_close(unsigned int vcpu, void *udata)
{
    (void)vcpu; (void)udata;
    if (!st.open)
        return;
    uint64_t count = st.executed - st.opened_at;
    st.open = 0;
    if (st.marks.verbose) {
        char line[80];
        snprintf(line, sizeof line, "insncount: window %" PRIu64 " %" PRIu64 "\n", st.n, count);
        qemu_plugin_outs(line);
    }
    st.n++;
    st.sum += count;
    if (count < st.min) st.min = count;
    if (count > st.max) st.max = count;
}

/* Blocks without a marker get one inline add per execution; a block holding a marker is
 * counted instruction by instruction, so the window edges fall on exact instructions (the
 * marker callbacks run before their instruction's own add). */
static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
    (void)id;
    size_t n = qemu_plugin_tb_n_insns(tb);
    int marked = 0;
    for (size_t i = 0; i < n && !marked; i++) {
        uint64_t pc = qemu_plugin_insn_vaddr(qemu_plugin_tb_get_insn(tb, i));
        marked = pc == st.marks.start || pc == st.marks.stop;
    }
    if (!marked) {
        qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &st.executed, n);
        return;
    }
    for (size_t i = 0; i < n; i++) {
        struct qemu_plugin_insn *insn = qemu_plugin_tb_get_insn(tb, i);
        uint64_t pc = qemu_plugin_insn_vaddr(insn);
        if (pc == st.marks.start)
            qemu_plugin_register_vcpu_insn_exec_cb(insn, window_open, QEMU_PLUGIN_CB_NO_REGS, NULL);
        else if (pc == st.marks.stop)
            qemu_plugin_register_vcpu_insn_exec_cb(insn, window_close, QEMU_PLUGIN_CB_NO_REGS, NULL);
        qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &st.executed, 1);
    }
}

static void at_exit_report(qemu_plugin_id_t id, void *udata)
{
    (void)id; (void)udata;
    char line[160];
    snprintf(line, sizeof line, "insncount: total %" PRIu64 "\n", st.executed);
    qemu_plugin_outs(line);
    if (st.marks.start != UINT64_MAX) {
        snprintf(line, sizeof line, "insncount: windows %" PRIu64 " sum %" PRIu64 " min %" PRIu64 " max %" PRIu64 "\n",
                 st.n, st.sum, st.n ? st.min : 0, st.max);
        qemu_plugin_outs(line);
    }
}

__attribute__((visibility("default")))
int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv)
{
    (void)info;
    return install_marker_plugin("insncount", id, argc, argv, &st.marks, on_translate, at_exit_report);
}
