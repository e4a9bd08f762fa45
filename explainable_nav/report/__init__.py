"""A run report from recordings: what the robot planned, said and changed, as one HTML page.

ROS-free: :mod:`explainable_nav.ros.recording.report_read` decodes the MCAP messages into the plain
data of :mod:`~explainable_nav.report.data`; :mod:`~explainable_nav.report.maps` draws each
distinct map once (:func:`explainable_nav.navigation.pictures.render`) and
:mod:`~explainable_nav.report.html` writes the page, routes drawn as SVG over those maps.
"""
