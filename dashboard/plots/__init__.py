"""The dashboard's plots: engine results in (SI), plots out in display units; no widgets, no session.

    style           colours, the plot height and the options every plot uses (both backends), the placeholder
    layouts         what each result plot shows, as plain numbers (read by both drawings below)
    results         the result plots as HoloViews (the exports' PNG/SVG/HTML; the static profile on the page)
    bokeh_figures   the live result plots of the page as native Bokeh figures, updated in place
    well            the trajectory (plan, section, DLS, the station table) and the string diagram
    td, gain, design_map   the plots of those tabs
"""
