#include "idl_shim.h"

#include <stdlib.h>

#include "idl/file.h"
#include "idl/processor.h"
#include "idl/tree.h"
#include "idlc/generator.h"

shim_kind shim_kind_of(const void *node)
{
  if (idl_is_module(node)) return SHIM_MODULE;
  if (idl_is_struct(node)) return SHIM_STRUCT;
  if (idl_is_enum(node)) return SHIM_ENUM;
  if (idl_is_union(node)) return SHIM_UNION;
  if (idl_is_bitmask(node)) return SHIM_BITMASK;
  if (idl_is_typedef(node) || idl_is_alias(node)) return SHIM_TYPEDEF;
  if (idl_is_sequence(node)) return SHIM_SEQUENCE;
  if (idl_is_string(node)) return SHIM_STRING;
  if (idl_is_base_type(node)) return SHIM_BASE;
  return SHIM_OTHER;
}

shim_base shim_base_of(const void *type_spec)
{
  switch (idl_type(type_spec)) {
    case IDL_BOOL: return SHIM_B_BOOL;
    case IDL_CHAR: return SHIM_B_CHAR;
    case IDL_INT8: return SHIM_B_INT8;
    case IDL_OCTET: case IDL_UINT8: return SHIM_B_UINT8;
    case IDL_SHORT: case IDL_INT16: return SHIM_B_INT16;
    case IDL_USHORT: case IDL_UINT16: return SHIM_B_UINT16;
    case IDL_LONG: case IDL_INT32: return SHIM_B_INT32;
    case IDL_ULONG: case IDL_UINT32: return SHIM_B_UINT32;
    case IDL_LLONG: case IDL_INT64: return SHIM_B_INT64;
    case IDL_ULLONG: case IDL_UINT64: return SHIM_B_UINT64;
    case IDL_FLOAT: return SHIM_B_FLOAT;
    case IDL_DOUBLE: return SHIM_B_DOUBLE;
    default: return SHIM_B_UNSUPPORTED;
  }
}

const char *shim_identifier(const void *node) { return idl_identifier(node); }

const void *shim_parent_module(const void *node)
{
  for (const void *p = idl_parent(node); p; p = idl_parent(p))
    if (idl_is_module(p)) return p;
  return NULL;
}

const void *shim_next(const void *node) { return idl_next(node); }

const char *shim_location(const void *node, uint32_t *line)
{
  const idl_location_t *loc = idl_location(node);
  *line = loc ? loc->first.line : 0;
  return (loc && loc->first.file && loc->first.file->name) ? loc->first.file->name : "?";
}

bool shim_in_main_file(const void *pstate, const void *node)
{
  const idl_location_t *loc = idl_location(node);
  return loc && loc->first.source == ((const idl_pstate_t *)pstate)->sources;
}

bool shim_is_topic(const void *pstate, const void *node)
{
  return idl_is_topic(node, ((const idl_pstate_t *)pstate)->keylists);
}

const void *shim_root(const void *pstate) { return ((const idl_pstate_t *)pstate)->root; }
const char *shim_main_path(const void *pstate) { return ((const idl_pstate_t *)pstate)->sources->path->name; }
const void *shim_first_include(const void *pstate) { return ((const idl_pstate_t *)pstate)->sources->includes; }
const void *shim_next_include(const void *include) { return ((const idl_source_t *)include)->next; }
const char *shim_include_name(const void *include) { return ((const idl_source_t *)include)->file->name; }

const void *shim_module_definitions(const void *module) { return ((const idl_module_t *)module)->definitions; }

bool shim_struct_has_base(const void *node) { return ((const idl_struct_t *)node)->inherit_spec != NULL; }

int shim_struct_extensibility(const void *node)
{
  if (idl_is_extensible(node, IDL_MUTABLE)) return 2;
  if (idl_is_extensible(node, IDL_APPENDABLE)) return 1;
  return 0;
}

const void *shim_struct_members(const void *node) { return ((const idl_struct_t *)node)->members; }
const void *shim_member_type_spec(const void *member) { return ((const idl_member_t *)member)->type_spec; }
const void *shim_member_declarators(const void *member) { return ((const idl_member_t *)member)->declarators; }
bool shim_member_is_key(const void *member) { return ((const idl_member_t *)member)->key.value; }

bool shim_member_is_optional_or_external(const void *member)
{
  const idl_member_t *m = member;
  return m->optional.value || m->external.value;
}

uint32_t shim_declarator_dims(const void *declarator, uint32_t *dims, uint32_t max)
{
  uint32_t n = 0;
  for (const idl_node_t *e = ((const idl_declarator_t *)declarator)->const_expr; e; e = e->next) {
    if (n < max) dims[n] = ((const idl_literal_t *)e)->value.uint32;
    n++;
  }
  return n;
}

const void *shim_sequence_element(const void *seq) { return ((const idl_sequence_t *)seq)->type_spec; }
uint32_t shim_bound(const void *node) { return idl_is_bounded(node) ? idl_bound(node) : 0; }

const void *shim_enum_enumerators(const void *node) { return ((const idl_enum_t *)node)->enumerators; }
uint32_t shim_enumerator_value(const void *enumerator) { return ((const idl_enumerator_t *)enumerator)->value.value; }

int shim_out_file(const char *path, const char *output_dir, const char *base_dir, const char *ext, char **out)
{
  return idl_generate_out_file(path, output_dir, base_dir, ext, out, false) < 0 ? -1 : 0;
}

__attribute__((visibility("default"))) int generate(const idl_pstate_t *pstate, const idlc_generator_config_t *config)
{
  return cairn_reflect_generate(pstate, config->output_dir, config->base_dir) == 0 ? IDL_RETCODE_OK
                                                                                   : IDL_RETCODE_SEMANTIC_ERROR;
}
