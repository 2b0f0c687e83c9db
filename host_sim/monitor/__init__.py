"""The live view: the firmware's telemetry decoded and placed on its clock (telemetry), and
the bokeh page that draws it (page).
"""
