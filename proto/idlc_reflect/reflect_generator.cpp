// An idlc generator plugin (`idlc -l libcairn_idlc_reflect.so file.idl`) that emits, next to the C
// types of the stock C backend, C++ reflection tables (cairn/wire/reflect.hpp) for every struct
// and enum of the file: field names, offsets, kinds, bounds, nesting and the topic descriptor.
//
// The tables are computed by the C++ compiler from the C structs (offsetof / sizeof on the
// generated types), so they cannot disagree with the layout that Cyclone DDS serializes.
//
// Supported: base types except long double / wchar, strings (bounded or not), sequences (bounded
// or not), arrays (any rank), structs, enums. Unions, bitmasks, typedefs, inheritance and
// @optional/@external members are rejected with a message naming the construct.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "idl_shim.h"

namespace {

struct Unsupported : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string Where(const void* node) {
  std::uint32_t line = 0;
  const char* file = shim_location(node, &line);
  return std::string(file) + ":" + std::to_string(line);
}

/// Module path of a declaration, outermost first.
std::vector<std::string> ScopeOf(const void* node) {
  std::vector<std::string> scope;
  for (const void* p = shim_parent_module(node); p; p = shim_parent_module(p)) {
    scope.insert(scope.begin(), shim_identifier(p));
  }
  return scope;
}

std::string Join(const std::vector<std::string>& parts, const std::string& sep) {
  std::string out;
  for (size_t i = 0; i < parts.size(); ++i) out += (i ? sep : "") + parts[i];
  return out;
}

std::string CName(const void* node) {
  auto scope = ScopeOf(node);
  scope.push_back(shim_identifier(node));
  return Join(scope, "_");
}

std::string ScopedName(const void* node) {
  auto scope = ScopeOf(node);
  scope.push_back(shim_identifier(node));
  return Join(scope, "::");
}

const char* BaseKind(const void* type_spec) {
  switch (shim_base_of(type_spec)) {
    case SHIM_B_BOOL: return "kBool";
    case SHIM_B_CHAR: return "kChar";
    case SHIM_B_INT8: return "kInt8";
    case SHIM_B_UINT8: return "kUInt8";
    case SHIM_B_INT16: return "kInt16";
    case SHIM_B_UINT16: return "kUInt16";
    case SHIM_B_INT32: return "kInt32";
    case SHIM_B_UINT32: return "kUInt32";
    case SHIM_B_INT64: return "kInt64";
    case SHIM_B_UINT64: return "kUInt64";
    case SHIM_B_FLOAT: return "kFloat";
    case SHIM_B_DOUBLE: return "kDouble";
    case SHIM_B_UNSUPPORTED: break;
  }
  return nullptr;
}

/// Emits the TypeRef initializer of a value whose C lvalue (in an unevaluated context) is `expr`.
/// Element TypeRefs of sequences and arrays become named constants appended to `decls`.
class TypeRefWriter {
 public:
  explicit TypeRefWriter(std::string* decls) : decls_(decls) {}

  std::string Value(const void* type_spec, const std::vector<uint32_t>& dims, const std::string& expr,
                    const std::string& symbol) {
    if (!dims.empty()) {
      std::vector<uint32_t> inner(dims.begin() + 1, dims.end());
      const std::string elem = symbol + "_e";
      Define(elem, Value(type_spec, inner, expr + "[0]", elem));
      return "{Kind::kArray, sizeof(" + expr + "), " + std::to_string(dims.front()) + ", &" + elem +
             ", nullptr, nullptr}";
    }
    switch (shim_kind_of(type_spec)) {
      case SHIM_SEQUENCE: {
        const std::string elem = symbol + "_e";
        Define(elem, Value(shim_sequence_element(type_spec), {}, expr + "._buffer[0]", elem));
        return "{Kind::kSequence, sizeof(" + expr + "), " + std::to_string(shim_bound(type_spec)) + ", &" + elem +
               ", nullptr, nullptr}";
      }
      case SHIM_STRING:
        if (const uint32_t bound = shim_bound(type_spec)) {
          return "{Kind::kBoundedString, sizeof(" + expr + "), " + std::to_string(bound) + ", nullptr, nullptr, nullptr}";
        }
        return "{Kind::kString, sizeof(" + expr + "), 0, nullptr, nullptr, nullptr}";
      case SHIM_STRUCT:
        if (shim_struct_has_base(type_spec)) throw Unsupported(Where(type_spec) + ": struct inheritance is not supported");
        return "{Kind::kStruct, sizeof(" + expr + "), 0, nullptr, &" + CName(type_spec) + "_info, nullptr}";
      case SHIM_ENUM:
        return "{Kind::kEnum, sizeof(" + expr + "), 0, nullptr, nullptr, &" + CName(type_spec) + "_enum}";
      case SHIM_BASE:
        if (const char* kind = BaseKind(type_spec)) {
          return std::string("{Kind::") + kind + ", sizeof(" + expr + "), 0, nullptr, nullptr, nullptr}";
        }
        break;
      case SHIM_TYPEDEF:
        throw Unsupported(Where(type_spec) + ": typedefs are not supported by idlc_reflect; spell the type out");
      default:
        break;
    }
    throw Unsupported(Where(type_spec) + ": type not supported by idlc_reflect (union, bitmask, wchar, long double, fixed)");
  }

 private:
  void Define(const std::string& name, const std::string& init) {
    *decls_ += "constexpr TypeRef " + name + " = " + init + ";\n";
  }
  std::string* decls_;
};

std::vector<uint32_t> ArrayDims(const void* declarator) {
  uint32_t dims[8];
  const uint32_t rank = shim_declarator_dims(declarator, dims, 8);
  if (rank > 8) throw Unsupported(Where(declarator) + ": arrays of rank above 8 are not supported");
  return {dims, dims + rank};
}

struct Output {
  std::string header_decls;   // extern declarations
  std::string header_traits;  // Reflect<T> specialisations
  std::string source;
  std::vector<std::string> struct_cnames;
};

void EmitEnum(const void* node, Output* out) {
  const std::string cname = CName(node);
  out->header_decls += "extern const EnumInfo " + cname + "_enum;\n";
  std::string values;
  uint32_t count = 0;
  for (const void* e = shim_enum_enumerators(node); e; e = shim_next(e)) {
    values += "  {\"" + std::string(shim_identifier(e)) + "\", " + std::to_string(shim_enumerator_value(e)) + "},\n";
    ++count;
  }
  out->source += "namespace {\nconstexpr Enumerator " + cname + "_values[] = {\n" + values + "};\n}\n";
  out->source += "const EnumInfo " + cname + "_enum = {\"" + ScopedName(node) + "\", " + cname + "_values, " +
                 std::to_string(count) + "};\n\n";
}

void EmitStruct(const void* pstate, const void* node, Output* out) {
  const std::string cname = CName(node);
  if (shim_struct_has_base(node)) throw Unsupported(Where(node) + ": struct inheritance is not supported");
  std::string decls;
  std::string fields;
  uint32_t count = 0;
  TypeRefWriter writer(&decls);
  for (const void* m = shim_struct_members(node); m; m = shim_next(m)) {
    if (shim_member_is_optional_or_external(m)) {
      throw Unsupported(Where(m) + ": @optional / @external members are not supported");
    }
    for (const void* d = shim_member_declarators(m); d; d = shim_next(d)) {
      const std::string field = shim_identifier(d);
      const std::string symbol = cname + "__" + field;
      const std::string type = writer.Value(shim_member_type_spec(m), ArrayDims(d), "::" + cname + "{}." + field, symbol);
      fields += "  {\"" + field + "\", offsetof(::" + cname + ", " + field + "), " + type + ", " +
                (shim_member_is_key(m) ? "true" : "false") + "},\n";
      ++count;
    }
  }
  static const char* const kExt[] = {"kFinal", "kAppendable", "kMutable"};
  const bool topic = shim_is_topic(pstate, node);
  out->header_decls += "extern const StructInfo " + cname + "_info;\n";
  out->header_traits += "template <>\nstruct Reflect<::" + cname +
                        "> {\n  static const StructInfo& Info() { return generated::" + cname + "_info; }\n};\n";
  out->source += "namespace {\n" + decls + "constexpr FieldInfo " + cname + "_fields[] = {\n" + fields + "};\n}\n";
  out->source += "const StructInfo " + cname + "_info = {\"" + ScopedName(node) + "\", \"" + cname + "\", sizeof(::" +
                 cname + "), alignof(::" + cname + "), " + cname + "_fields, " + std::to_string(count) + ", " +
                 (topic ? "&::" + cname + "_desc" : std::string("nullptr")) + ", Extensibility::" +
                 kExt[shim_struct_extensibility(node)] + "};\n\n";
  out->struct_cnames.push_back(cname);
}

void Walk(const void* pstate, const void* node, Output* out) {
  for (; node; node = shim_next(node)) {
    const shim_kind kind = shim_kind_of(node);
    if (kind == SHIM_MODULE) {
      Walk(pstate, shim_module_definitions(node), out);
    } else if (!shim_in_main_file(pstate, node)) {
      continue;
    } else if (kind == SHIM_STRUCT) {
      EmitStruct(pstate, node, out);
    } else if (kind == SHIM_ENUM) {
      EmitEnum(node, out);
    } else if (kind == SHIM_UNION || kind == SHIM_BITMASK || kind == SHIM_TYPEDEF) {
      throw Unsupported(Where(node) + ": unions, bitmasks and typedefs are not supported by idlc_reflect");
    }
  }
}

std::string StripIdl(std::string path) {
  if (path.size() > 4 && path.compare(path.size() - 4, 4, ".idl") == 0) path.resize(path.size() - 4);
  return path;
}

std::string Identifier(const std::string& s) {
  std::string id = s;
  for (char& c : id) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return id;
}

/// The path of the IDL file relative to the base directory (as other files include it).
std::string RelativeName(const char* path, const char* base_dir) {
  std::string p = path;
  if (base_dir && *base_dir) {
    std::string base = base_dir;
    if (base.back() != '/') base += '/';
    if (p.compare(0, base.size(), base) == 0) return p.substr(base.size());
  }
  const auto slash = p.find_last_of('/');
  return slash == std::string::npos ? p : p.substr(slash + 1);
}

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f) throw std::runtime_error("cannot write " + path);
}

}  // namespace

extern "C" int cairn_reflect_generate(const void* pstate, const char* output_dir, const char* base_dir) {
  try {
    const char* path = shim_main_path(pstate);
    const std::string rel = StripIdl(RelativeName(path, base_dir));
    const std::string file_id = Identifier(rel);

    Output out;
    Walk(pstate, shim_root(pstate), &out);

    std::string includes;
    for (const void* inc = shim_first_include(pstate); inc; inc = shim_next_include(inc)) {
      includes += "#include \"" + StripIdl(shim_include_name(inc)) + ".reflect.hpp\"\n";
    }
    std::ostringstream h;
    h << "// Generated by cairn idlc_reflect from " << rel << ".idl. Do not edit.\n#pragma once\n\n"
      << "#include <span>\n\n#include \"cairn/wire/reflect.hpp\"\n#include \"" << rel << ".h\"\n" << includes
      << "\nnamespace cairn::wire {\nnamespace generated {\n" << out.header_decls << "/// The structs of " << rel
      << ".idl.\nstd::span<const StructInfo* const> Types_" << file_id << "();\n}  // namespace generated\n\n"
      << out.header_traits << "}  // namespace cairn::wire\n";

    std::ostringstream c;
    c << "// Generated by cairn idlc_reflect from " << rel << ".idl. Do not edit.\n#include \"" << rel
      << ".reflect.hpp\"\n\n#include <cstddef>\n\n"
      << "namespace cairn::wire::generated {\n\n" << out.source << "namespace {\nconstexpr const StructInfo* k_types[] = {\n";
    for (const auto& st : out.struct_cnames) c << "  &" << st << "_info,\n";
    if (out.struct_cnames.empty()) c << "  nullptr,\n";
    c << "};\n}  // namespace\n\nstd::span<const StructInfo* const> Types_" << file_id << "() {\n  return {k_types, "
      << out.struct_cnames.size() << "};\n}\n\n}  // namespace cairn::wire::generated\n";

    char* header_path = nullptr;
    char* source_path = nullptr;
    if (shim_out_file(path, output_dir, base_dir, "reflect.hpp", &header_path) != 0 ||
        shim_out_file(path, output_dir, base_dir, "reflect.cpp", &source_path) != 0) {
      std::fprintf(stderr, "idlc_reflect: cannot make output paths for %s\n", path);
      return 1;
    }
    WriteFile(header_path, h.str());
    WriteFile(source_path, c.str());
    std::free(header_path);
    std::free(source_path);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "idlc_reflect: %s\n", e.what());
    return 1;
  }
}
