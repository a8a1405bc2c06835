# cairn-allocator: allocator.Allocate over the mesh; a thin adapter over cairn_mdvrp.
cairn_stateless_service(allocator BINARY cairn-allocator CORE cairn::mdvrp)
