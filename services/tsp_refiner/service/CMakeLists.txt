# cairn-tsp-refiner: tsp_refiner.Refine over the mesh; a thin adapter over cairn_refiner.
cairn_stateless_service(refiner BINARY cairn-tsp-refiner CORE cairn::refiner)
