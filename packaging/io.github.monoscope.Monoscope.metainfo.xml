<?xml version="1.0" encoding="UTF-8"?>
<component type="desktop-application">
  <id>io.github.monoscope.Monoscope</id>
  <metadata_license>CC0-1.0</metadata_license>
  <project_license>MIT</project_license>
  <name>Monoscope</name>
  <summary>Debug bearing-only localization and SLAM logs frame by frame</summary>
  <description>
    <p>
      Monoscope replays the logs of a wheeled robot with odometry and one camera, estimates
      where the robot is and what the map looks like, and shows every decision its estimator
      makes: features, matches, particles and landmark hypotheses. Noise parameters can be
      tuned live.
    </p>
  </description>
  <launchable type="desktop-id">io.github.monoscope.Monoscope.desktop</launchable>
  <url type="homepage">https://github.com/monoscope/monoscope</url>
  <developer_name>Monoscope developers</developer_name>
  <provides>
    <binary>monoscope</binary>
    <binary>monoscope-cli</binary>
  </provides>
  <categories>
    <category>Science</category>
  </categories>
  <releases>
    <release version="0.1.0" date="2026-12-14"/>
  </releases>
  <content_rating type="oars-1.1"/>
</component>
