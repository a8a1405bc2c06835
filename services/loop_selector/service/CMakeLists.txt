# cairn-loop-selector: loop_selector.SelectLoops over the mesh; a thin adapter over cairn_loop_selector.
cairn_stateless_service(loop_selector BINARY cairn-loop-selector CORE cairn::loop_selector)
