""".xacro input (pingrasp/hand/xacro_input.py): expanded by the xacro package when it is installed, otherwise a
clear error that says how to expand the file."""

import sys

import pytest

import pingrasp as pg

XACRO = """<?xml version="1.0"?>
<robot name="xhand" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="len" value="0.04"/>
  <xacro:macro name="finger" params="name y">
    <link name="${name}_1"/><link name="${name}_2"/><link name="${name}_tip"/>
    <joint name="${name}_j1" type="revolute"><parent link="palm"/><child link="${name}_1"/>
      <origin xyz="0 ${y} 0.05"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <joint name="${name}_j2" type="revolute"><parent link="${name}_1"/><child link="${name}_2"/>
      <origin xyz="${len} 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <joint name="${name}_tip_joint" type="fixed"><parent link="${name}_2"/><child link="${name}_tip"/>
      <origin xyz="${len} 0 0"/></joint>
  </xacro:macro>
  <link name="palm"/>
  <xacro:finger name="thumb" y="-0.03"/>
  <xacro:finger name="index" y="0.0"/>
  <xacro:finger name="middle" y="0.03"/>
</robot>
"""


def test_without_xacro_the_error_says_how_to_expand(tmp_path, monkeypatch):
    p = tmp_path / "hand.urdf.xacro"
    p.write_text(XACRO)
    monkeypatch.setitem(sys.modules, "xacro", None)
    with pytest.raises(pg.URDFError) as exc:
        pg.Hand.from_urdf(p)
    msg = str(exc.value)
    assert 'pip install "pingrasp[xacro]"' in msg and "xacro hand.urdf.xacro > hand.urdf, then load hand.urdf" in msg


def test_xacro_is_expanded(tmp_path):
    pytest.importorskip("xacro")
    p = tmp_path / "hand.urdf.xacro"
    p.write_text(XACRO)
    hand = pg.Hand.from_urdf(p)
    assert dict(hand.fingers) == {"thumb": "thumb_tip", "index": "index_tip", "middle": "middle_tip"}
    assert hand.actuated_joint_names[:2] == ("thumb_j1", "thumb_j2") and hand.urdf_path.suffix == ".urdf"
    assert pg.Hand.from_urdf(p).urdf_path == hand.urdf_path          # expanded once
    bad = tmp_path / "bad.xacro"
    bad.write_text(XACRO.replace('value="0.04"', 'value="$(find no_such_package)"'))
    with pytest.raises(pg.URDFError, match="xacro could not expand it .*xacro bad.xacro > bad.urdf"):
        pg.Hand.from_urdf(bad)
