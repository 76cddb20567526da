"""Seeing the runs: meshcat playback (live or one HTML file) and matplotlib figures.

``drake_gov.visualization.meshcat`` holds the MeshcatNavigationVisualizer system (the world
it draws and the camera: ``scene``); ``playback.playback_html`` writes the recorded file;
``live_page.FramedMeshcatPage`` serves the live page framed in any window;
``drake_gov.visualization.plots`` the paper-style figures. All import lazily so that
``import drake_gov`` stays light.
"""


def __getattr__(name):
    if name in ("MeshcatNavigationVisualizer", "MeshcatNavigationVisualizerParams", "add_meshcat_visualizer"):
        from drake_gov.visualization import meshcat  # lazily: import drake_gov stays light

        return getattr(meshcat, name)
    raise AttributeError(name)
