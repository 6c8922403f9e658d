"""The dashboard's tabs, one module each: a `pn.viewable.Viewer` whose inputs are `param` parameters, with the
widgets made from them and the plots it shows. A view imports the session's state, the forms, the plots and
`dashboard.common`, never a sibling view.

    trajectory   survey upload, bit depth, stations, plan and section
    string       the drill string from the bit up, the component library
    oscillator   the tool, its placement and geometry
    operation    hole, friction, mud, slide drilling, numerics
    results      Results, Parameter sweep and Static profile
    td           torque & drag: buckling, broomstick, friction calibration
    gain         where the gain comes from
    design_map   the design map and the uncertainty band, here or on a dask cluster
"""
