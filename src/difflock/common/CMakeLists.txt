difflock_add_module(NAME common SOURCES error.cpp output_dir.cpp config.cpp
                   DEPS tomlplusplus::tomlplusplus)
