/*
 * imagine_tamp_plugin.h — the C ABI of imagine-tamp stream plugins, version 2.
 *
 * A plugin is a shared library exporting one function,
 *
 *     const ImtPluginDescriptor *imagine_tamp_plugin_v2(void);
 *
 * returning a descriptor that stays valid until the host calls its destroy_plugin. This file
 * mirrors plugins/sdk/src/abi.rs field for field (a test of the SDK compiles it and compares
 * every size and offset); the Rust SDK is the easier way to write a plugin, this header is
 * for C and C++ ones.
 *
 * Rules:
 *  - Pointers passed to the plugin (inputs, the context, sinks) are borrowed for the call
 *    only; copy what you keep. Outputs go through the ImtOutputSink callbacks, which copy
 *    them into host memory before returning. The host never frees plugin memory: instances
 *    are released by destroy_instance, the plugin by destroy_plugin.
 *  - Every function returns an ImtStatus. After a status other than IMT_STATUS_OK and
 *    IMT_STATUS_EXHAUSTED the host calls last_error on the same thread, before any other
 *    call, to get the message.
 *  - No function may let a C++ exception escape; catch everything and return
 *    IMT_STATUS_INTERNAL.
 *  - Strings are UTF-8, not NUL-terminated (ImtStr).
 *  - The host may call streams from several threads at once, but never two calls on one
 *    instance at the same time. Call an ImtOutputSink's functions only on the thread that
 *    called you, before you return.
 */
#ifndef IMAGINE_TAMP_PLUGIN_H
#define IMAGINE_TAMP_PLUGIN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define IMT_ABI_VERSION 2u
#define IMT_ENTRY_SYMBOL "imagine_tamp_plugin_v2"

typedef int32_t ImtStatus;
#define IMT_STATUS_OK 0
#define IMT_STATUS_EXHAUSTED 1
#define IMT_STATUS_FAILED 2
#define IMT_STATUS_BAD_INPUT 3
#define IMT_STATUS_INTERNAL 4

/* Stream kinds. */
#define IMT_KIND_SAMPLER 0u
#define IMT_KIND_FUNCTION 1u
#define IMT_KIND_TEST 2u
#define IMT_KIND_COST 3u

/* ImtStreamInfo.flags */
#define IMT_STREAM_HAS_BATCH 1u

/* Value kinds and their data layouts. */
#define IMT_VALUE_SYMBOL 1u     /* no data; the name is in ImtValue.name */
#define IMT_VALUE_POSE 2u       /* [x, y, z, qx, qy, qz, qw] */
#define IMT_VALUE_GRASP 3u      /* tool pose in the object frame (7), approach, width, kind */
#define IMT_VALUE_CONF 4u       /* joint values */
#define IMT_VALUE_TRAJECTORY 5u /* [n, joints, times (n), waypoints (n * joints, row-major)] */
#define IMT_VALUE_VIEWPOINT 6u  /* eye (3), look-at (3), optical pose (7), conf (any) */
#define IMT_VALUE_NUMBER 7u     /* [x] */
#define IMT_VALUE_CUSTOM_MIN 1024u
#define IMT_POSE_LEN 7
#define IMT_GRASP_LEN 10
#define IMT_VIEWPOINT_FIXED_LEN 13
#define IMT_TRAJECTORY_HEADER_LEN 2
#define IMT_GRASP_TOP 0.0
#define IMT_GRASP_SIDE 1.0

/* Scene object shapes and what ImtSceneObject.dimensions holds. */
#define IMT_SHAPE_BOX 0u      /* half extents x, y, z */
#define IMT_SHAPE_CYLINDER 1u /* radius, half height, 0 (axis along local z) */
#define IMT_SHAPE_SPHERE 2u   /* radius, 0, 0 */
#define IMT_SHAPE_CAPSULE 3u  /* radius, half height of the core segment, 0 */
#define IMT_SHAPE_MESH 4u     /* half extents of the local bounds */

/* ImtContext.flags */
#define IMT_CONTEXT_HAS_SCENE 1u
#define IMT_CONTEXT_HAS_ROBOT 2u

typedef struct ImtStr {
    const uint8_t *ptr; /* may be NULL when len is 0 */
    size_t len;
} ImtStr;

typedef struct ImtValue {
    uint32_t kind;
    uint32_t reserved; /* 0 */
    const double *data;
    size_t len;
    ImtStr name;
} ImtValue;

typedef struct ImtSceneObject {
    ImtStr name;
    uint32_t shape;
    uint32_t movable; /* 1 or 0 */
    double dimensions[3];
    double pose[7]; /* world pose [x, y, z, qx, qy, qz, qw] */
} ImtSceneObject;

typedef struct ImtRegion {
    ImtStr name;
    ImtStr surface;
    double pose[7]; /* centre of the rectangle; local z is the surface normal */
    double half_extents[2];
    double height_range[2];
} ImtRegion;

typedef struct ImtFluent {
    ImtStr predicate;
    const ImtValue *args;
    size_t args_len;
} ImtFluent;

typedef struct ImtContext {
    uint32_t struct_size; /* sizeof(ImtContext) as the host knows it */
    uint32_t flags;
    uint64_t seed; /* every random choice of the call derives from it */
    const double *robot_conf;
    size_t robot_conf_len;
    double robot_base[7];
    const ImtSceneObject *objects;
    size_t objects_len;
    const ImtRegion *regions;
    size_t regions_len;
    ImtStr target; /* empty when there is none */
    const ImtFluent *fluents;
    size_t fluents_len;
} ImtContext;

/*
 * next: push_output at most once (a test that holds may push an empty output or nothing),
 * then return IMT_STATUS_OK. evaluate_batch: per input tuple, push_output once per output,
 * then end_tuple with the tuple's status and message. push_output takes a whole output: its
 * values_len values in :outputs order and, when cost is not NULL, its cost (version 1 took
 * them through push_value, set_cost and end_output).
 */
typedef struct ImtOutputSink {
    void *host;
    ImtStatus (*push_output)(void *host, const ImtValue *values, size_t values_len,
                             const double *cost);
    ImtStatus (*end_tuple)(void *host, ImtStatus status, ImtStr message);
} ImtOutputSink;

typedef struct ImtStreamInfo {
    ImtStr name;
    ImtStr description;
    uint32_t kind;
    uint32_t inputs;
    uint32_t outputs;
    uint32_t flags;
} ImtStreamInfo;

typedef ImtStatus (*ImtInstantiateFn)(void *plugin, uint32_t stream, const ImtValue *inputs,
                                      size_t inputs_len, const ImtContext *ctx,
                                      void **instance_out);
typedef ImtStatus (*ImtNextFn)(void *plugin, void *instance, const ImtOutputSink *sink);
typedef void (*ImtDestroyInstanceFn)(void *plugin, void *instance);
typedef ImtStatus (*ImtEvaluateBatchFn)(void *plugin, uint32_t stream, const ImtValue *inputs,
                                        size_t tuples, const ImtContext *ctx,
                                        size_t max_outputs, const ImtOutputSink *sink);
/* Copies at most capacity bytes of this thread's last error message; returns its length. */
typedef size_t (*ImtLastErrorFn)(void *plugin, uint8_t *buffer, size_t capacity);
typedef void (*ImtDestroyPluginFn)(void *plugin);

typedef struct ImtPluginDescriptor {
    uint32_t abi_version; /* IMT_ABI_VERSION */
    uint32_t struct_size; /* sizeof(ImtPluginDescriptor) */
    ImtStr plugin_name;
    ImtStr plugin_version;
    const ImtStreamInfo *streams;
    size_t stream_count;
    void *plugin;                          /* passed to every function below */
    ImtInstantiateFn instantiate;          /* required */
    ImtNextFn next;                        /* required */
    ImtDestroyInstanceFn destroy_instance; /* required */
    ImtEvaluateBatchFn evaluate_batch;     /* optional (NULL) */
    ImtLastErrorFn last_error;             /* required */
    ImtDestroyPluginFn destroy_plugin;     /* optional (NULL) */
} ImtPluginDescriptor;

typedef const ImtPluginDescriptor *(*ImtEntryFn)(void);

#ifdef __cplusplus
}
#endif

#endif /* IMAGINE_TAMP_PLUGIN_H */
