"""JSBSim: aircraft files made from a JSBSim model, and the cross-check against it.

- :mod:`.fdm`        JSBSim's flight dynamics model driven from Python (load, states, forces)
- :mod:`.flight`     JSBSim's own trimmed turn, linear model and elevator step
- :mod:`.importer`   an aircraft file from a JSBSim model (probe and fit)
- :mod:`.crosscheck` the same pull flown in JSBSim and in spiralctl

Inside these modules ``import jsbsim`` is the JSBSim package (absolute imports).
"""
