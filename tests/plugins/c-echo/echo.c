/*
 * A plugin written in C against plugins/sdk/include/imagine_tamp_plugin.h: `c-echo` gives
 * back its one input, and `c-scale` multiplies a number by 2 (refusing anything else), so the
 * tests can check that a C library is a plugin like any other.
 *
 * Build: cc -shared -fPIC -std=c11 -I plugins/sdk/include echo.c -o libc_echo.so
 */
#include <stdlib.h>
#include <string.h>

#include "imagine_tamp_plugin.h"

#define STR(s) {(const uint8_t *)(s), sizeof(s) - 1}

static _Thread_local char last_message[256];

static ImtStatus fail(ImtStatus status, const char *message) {
    strncpy(last_message, message, sizeof last_message - 1);
    last_message[sizeof last_message - 1] = '\0';
    return status;
}

typedef struct Instance {
    ImtValue value;
    double data[64];
    int done;
} Instance;

static ImtStatus instantiate(void *plugin, uint32_t stream, const ImtValue *inputs,
                             size_t inputs_len, const ImtContext *ctx, void **instance_out) {
    (void)plugin;
    (void)ctx;
    if (stream > 1) return fail(IMT_STATUS_INTERNAL, "no such stream");
    if (inputs_len != 1) return fail(IMT_STATUS_BAD_INPUT, "takes exactly one input");
    const ImtValue *in = &inputs[0];
    if (in->len > 64 || in->kind == IMT_VALUE_SYMBOL)
        return fail(IMT_STATUS_BAD_INPUT, "input 0 is too long or a symbol");
    if (stream == 1 && in->kind != IMT_VALUE_NUMBER)
        return fail(IMT_STATUS_BAD_INPUT, "input 0 should be a number");
    Instance *instance = calloc(1, sizeof *instance);
    if (!instance) return fail(IMT_STATUS_INTERNAL, "out of memory");
    instance->value = *in;
    if (in->len) memcpy(instance->data, in->data, in->len * sizeof(double));
    if (stream == 1) instance->data[0] *= 2.0;
    instance->value.data = instance->data;
    *instance_out = instance;
    return IMT_STATUS_OK;
}

static ImtStatus next(void *plugin, void *handle, const ImtOutputSink *sink) {
    (void)plugin;
    Instance *instance = handle;
    if (instance->done) return IMT_STATUS_EXHAUSTED;
    instance->done = 1;
    return sink->push_output(sink->host, &instance->value, 1, NULL);
}

static void destroy_instance(void *plugin, void *instance) {
    (void)plugin;
    free(instance);
}

static size_t last_error(void *plugin, uint8_t *buffer, size_t capacity) {
    (void)plugin;
    size_t len = strlen(last_message);
    memcpy(buffer, last_message, len < capacity ? len : capacity);
    return len;
}

static const ImtStreamInfo streams[] = {
    {STR("c-echo"), STR("gives back its input"), IMT_KIND_FUNCTION, 1, 1, 0},
    {STR("c-scale"), STR("doubles a number"), IMT_KIND_FUNCTION, 1, 1, 0},
};

static const ImtPluginDescriptor descriptor = {
    IMT_ABI_VERSION,
    sizeof(ImtPluginDescriptor),
    STR("c-echo"),
    STR("1.0.0"),
    streams,
    2,
    NULL,
    instantiate,
    next,
    destroy_instance,
    NULL, /* no batch entry: the host calls instantiate/next per tuple */
    last_error,
    NULL, /* static descriptor, nothing to free */
};

const ImtPluginDescriptor *imagine_tamp_plugin_v2(void) { return &descriptor; }
