/* A C view of the idl tree for the C++ generator: libcycloneddsidl's headers are C-only (they
 * forward-declare enums), so idl_shim.c answers the few questions the generator asks. Nodes are
 * opaque pointers into the tree. */
#ifndef CAIRN_IDL_SHIM_H
#define CAIRN_IDL_SHIM_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  SHIM_OTHER, SHIM_MODULE, SHIM_STRUCT, SHIM_ENUM, SHIM_UNION, SHIM_BITMASK, SHIM_TYPEDEF,
  SHIM_SEQUENCE, SHIM_STRING, SHIM_BASE
} shim_kind;

typedef enum {
  SHIM_B_UNSUPPORTED, SHIM_B_BOOL, SHIM_B_CHAR, SHIM_B_INT8, SHIM_B_UINT8, SHIM_B_INT16, SHIM_B_UINT16,
  SHIM_B_INT32, SHIM_B_UINT32, SHIM_B_INT64, SHIM_B_UINT64, SHIM_B_FLOAT, SHIM_B_DOUBLE
} shim_base;

shim_kind shim_kind_of(const void *node);
shim_base shim_base_of(const void *type_spec);
const char *shim_identifier(const void *node);
const void *shim_parent_module(const void *node); /* nearest enclosing module, or NULL */
const void *shim_next(const void *node);
const char *shim_location(const void *node, uint32_t *line);
bool shim_in_main_file(const void *pstate, const void *node);
bool shim_is_topic(const void *pstate, const void *node);

const void *shim_root(const void *pstate);
const char *shim_main_path(const void *pstate);
/* Include directives of the main file, as written. */
const void *shim_first_include(const void *pstate);
const void *shim_next_include(const void *include);
const char *shim_include_name(const void *include);

const void *shim_module_definitions(const void *module);

bool shim_struct_has_base(const void *node);
int shim_struct_extensibility(const void *node); /* 0 final, 1 appendable, 2 mutable */
const void *shim_struct_members(const void *node);
const void *shim_member_type_spec(const void *member);
const void *shim_member_declarators(const void *member);
bool shim_member_is_key(const void *member);
bool shim_member_is_optional_or_external(const void *member);
/* Array dimensions of a declarator: returns the rank, writes up to max dims. */
uint32_t shim_declarator_dims(const void *declarator, uint32_t *dims, uint32_t max);

const void *shim_sequence_element(const void *seq);
uint32_t shim_bound(const void *string_or_sequence); /* 0 = unbounded */

const void *shim_enum_enumerators(const void *node);
uint32_t shim_enumerator_value(const void *enumerator);

int shim_out_file(const char *path, const char *output_dir, const char *base_dir, const char *ext, char **out);

/* Implemented in C++: returns 0 on success. */
int cairn_reflect_generate(const void *pstate, const char *output_dir, const char *base_dir);

#ifdef __cplusplus
}
#endif

#endif
