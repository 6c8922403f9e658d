"""The Panel dashboard: the app built per session (`main` serves what `app.build` makes), and its rooms.

    views/           one module per tab: its Viewer (inputs as params, widgets, what it draws)
    plots/           what the plots show and how they look: the style every plot uses, the result plots
                     (layouts, HoloViews for the exports, native Bokeh for the page), the well, T&D, gain and map
    runs/            the engine run off the page: the result cache, the compute queue, the jobs, the per-session
                     runner
    state            the session's model (the case, units, results, messages); no widgets
    forms, units     the typed input boxes and the display units; sweep_settings, a sweep's range as a form
    common           helpers several views share (export bar, live plots, text panes)
    exports          PNG / SVG / HTML / CSV of each plot and the one-page report
    sentences        sentences and numbers for the user in display units; text: user text shown safely
    uploads          size-capped uploads parsed off the event loop; panel_fix: a fix for Panel's lost updates
"""
