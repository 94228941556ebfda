# muparser, pinned. scenes/expression.cc runs muparser's bytecode through its internal types
# (mu::ParserByteCode, mu::SToken, the mu::ECmdCode tokens and their fields) as muparser 2.3.3
# defines them, which another version may change without a compile error. To move the pin:
# compare the runners' table (kOperations) and Dispatch with the new version's
# ParserBase::ParseCmdCodeBulk and ParserByteCode, run ExpressionDifferentialTest (the runners
# against muparser's Eval()), then change the version here. Included by library_dependencies.cmake
# (the build and the installed package);
# tests/scenes/muparser_pin/ configures it against a muparser.pc of another version.
set(ARMBENCH_MUPARSER_VERSION 2.3.3)
pkg_check_modules(MUPARSER REQUIRED IMPORTED_TARGET muparser)
if(NOT MUPARSER_VERSION VERSION_EQUAL ARMBENCH_MUPARSER_VERSION)
  message(FATAL_ERROR
    "muparser ${MUPARSER_VERSION} found (pkg-config muparser), ${ARMBENCH_MUPARSER_VERSION} "
    "required: scenes/expression.cc runs muparser ${ARMBENCH_MUPARSER_VERSION}'s internal "
    "bytecode (mu::ParserByteCode, mu::SToken, mu::ECmdCode). Install muparser "
    "${ARMBENCH_MUPARSER_VERSION} (Debian 12's libmuparser-dev), or check the expression "
    "runners against ${MUPARSER_VERSION} and move the pin in cmake/muparser_pin.cmake.")
endif()
