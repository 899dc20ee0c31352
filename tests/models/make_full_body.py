"""Writes tests/models/full_body.osim: OpenSim's Gait2392 subject01 (models/opensim, CC BY 3.0,
Delp et al. 1990, Anderson and Pandy 1999, 2001) with arms and a head added, so that one model
has every joint type and transform function gaitgen compiles: 39 coordinates.

    python3 tests/models/make_full_body.py   (checks the result with `opensim`, 4.6)

Added per side: a shoulder GimbalJoint (3 coordinates) on an offset frame turned by body-fixed
X-Y-Z angles, an elbow PinJoint (1), a forearm CustomJoint whose rotation is a PolynomialFunction
of its coordinate and whose translations follow a NaturalCubicSpline, a MultiplierFunction of a
LinearFunction and a Constant (1), a wrist UniversalJoint (2); on the right a PlanarJoint finger
(3), on the left a SliderJoint finger (1); and a head welded to the torso. The masses and inertias
are made up, of the size of a human arm's: the model tests the compiler, not anatomy.
"""
import os

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def body(name, mass, com, inertia):
    v = lambda xs: " ".join(repr(float(x)) for x in xs)
    return f"""				<Body name="{name}">
					<mass>{mass!r}</mass>
					<mass_center>{v(com)}</mass_center>
					<inertia>{v(inertia)}</inertia>
				</Body>
"""


def frame(name, parent, translation, orientation):
    v = lambda xs: " ".join(repr(float(x)) for x in xs)
    return f"""						<PhysicalOffsetFrame name="{name}">
							<socket_parent>/bodyset/{parent}</socket_parent>
							<translation>{v(translation)}</translation>
							<orientation>{v(orientation)}</orientation>
						</PhysicalOffsetFrame>
"""


def coordinate(name, lo, hi):
    return f"""						<Coordinate name="{name}">
							<default_value>0</default_value>
							<range>{lo!r} {hi!r}</range>
							<locked>false</locked>
						</Coordinate>
"""


def joint(kind, name, parent, child, coordinates, extra=""):
    return f"""				<{kind} name="{name}">
					<socket_parent_frame>{parent[0]}</socket_parent_frame>
					<socket_child_frame>{child[0]}</socket_child_frame>
					<coordinates>
{"".join(coordinates)}					</coordinates>
					<frames>
{frame(*parent)}{frame(*child)}					</frames>
{extra}				</{kind}>
"""


def axis(label, coordinate, direction, function):
    return f"""						<TransformAxis name="{label}">
							<coordinates>{coordinate}</coordinates>
							<axis>{direction}</axis>
{function}						</TransformAxis>
"""


def arm(side, sign):
    bodies = (body(f"humerus_{side}", 2.0, (0, -0.16, 0), (0.012, 0.004, 0.013, 0.0003, 0, 0))
              + body(f"ulna_{side}", 1.2, (0, -0.12, 0.01), (0.006, 0.0012, 0.0055, 0, 0.0001, 0))
              + body(f"radius_{side}", 0.3, (0, -0.1, 0), (0.001, 0.0002, 0.001, 0, 0, 0))
              + body(f"hand_{side}", 0.45, (0, -0.07, 0), (0.0009, 0.0004, 0.0012, 0, 0, 5e-5))
              + body(f"finger_{side}", 0.05, (0, -0.02, 0), (2e-5, 5e-6, 2e-5, 0, 0, 0)))
    pro = f"pro_sup_{side}"
    transform = "					<SpatialTransform>\n" + "".join([
        axis("rotation1", pro, "-0.17 0.99 -0.02",
             "							<PolynomialFunction name=\"function\">\n"
             "								<coefficients>0.05 -0.1 1 0.02</coefficients>\n"
             "							</PolynomialFunction>\n"),
        axis("rotation2", "", "0 0 1",
             "							<Constant name=\"function\"><value>0</value></Constant>\n"),
        axis("rotation3", "", "1 0 0",
             "							<Constant name=\"function\"><value>0.2</value></Constant>\n"),
        axis("translation1", pro, "1 0 0",
             "							<NaturalCubicSpline name=\"function\">\n"
             "								<x>-1.6 -0.8 0 0.9 1.6</x>\n"
             "								<y>0.004 -0.002 0.001 0.006 -0.003</y>\n"
             "							</NaturalCubicSpline>\n"),
        axis("translation2", pro, "0 1 0",
             "							<MultiplierFunction name=\"function\">\n"
             "								<function><LinearFunction><coefficients>0.01 -0.002</coefficients></LinearFunction></function>\n"
             "								<scale>1.3</scale>\n"
             "							</MultiplierFunction>\n"),
        axis("translation3", "", "0 0 1",
             "							<Constant name=\"function\"><value>0.015</value></Constant>\n"),
    ]) + "					</SpatialTransform>\n"
    finger = (joint("PlanarJoint", "finger_r",
                    ("hand_r_finger", "hand_r", (0.01, -0.09, 0.0), (0.0, 0.0, 0.4)),
                    ("finger_r_base", "finger_r", (0.0, 0.01, 0.0), (0.2, 0.0, 0.0)),
                    [coordinate("finger_rz_r", -1, 1), coordinate("finger_tx_r", -0.1, 0.1),
                     coordinate("finger_ty_r", -0.1, 0.1)])
              if side == "r" else
              joint("SliderJoint", "finger_l",
                    ("hand_l_finger", "hand_l", (0.01, -0.09, 0.0), (0.0, 0.0, 0.4)),
                    ("finger_l_base", "finger_l", (0.0, 0.01, 0.0), (0.2, 0.0, 0.0)),
                    [coordinate("finger_slide_l", -0.05, 0.05)]))
    joints = (
        joint("GimbalJoint", f"shoulder_{side}",
              (f"torso_{side}_offset", "torso", (0.003, 0.37, sign * 0.17), (0.1, -0.2 * sign, 0.05)),
              (f"humerus_{side}_offset", f"humerus_{side}", (0, 0, 0), (0, 0, 0)),
              [coordinate(f"arm_{c}_{side}", -3, 3) for c in ["flexion", "adduction", "rotation"]])
        + joint("PinJoint", f"elbow_{side}",
                (f"humerus_{side}_elbow", f"humerus_{side}", (0.013, -0.286, -0.01), (-0.0229, 0.2284, 0.0)),
                (f"ulna_{side}_elbow", f"ulna_{side}", (0, 0, 0), (-0.0229, 0.2284, 0.0)),
                [coordinate(f"elbow_flex_{side}", 0, 2.6)])
        + joint("CustomJoint", f"radioulnar_{side}",
                (f"ulna_{side}_pro", f"ulna_{side}", (0.0004, -0.0115, 0.02), (0, 0, 0)),
                (f"radius_{side}_pro", f"radius_{side}", (0, 0, 0), (0, 0, 0)),
                [coordinate(pro, -1.6, 1.6)], transform)
        + joint("UniversalJoint", f"wrist_{side}",
                (f"radius_{side}_wrist", f"radius_{side}", (-0.0087, -0.2351, 0.0136), (0.3, 0.0, -0.1)),
                (f"hand_{side}_wrist", f"hand_{side}", (0, 0, 0), (0, 0, 0)),
                [coordinate(f"wrist_flex_{side}", -1.2, 1.2), coordinate(f"wrist_dev_{side}", -0.4, 0.4)])
        + finger)
    return bodies, joints


def main():
    text = open(os.path.join(ROOT, "models/opensim/gait2392_subject01.osim")).read()
    text = text.replace('<Model name="subject01">', '<Model name="full_body">', 1)
    bodies, joints = "", ""
    for side, sign in [("r", 1.0), ("l", -1.0)]:
        b, j = arm(side, sign)
        bodies, joints = bodies + b, joints + j
    bodies += body("head", 4.5, (0, 0.08, 0), (0.02, 0.015, 0.02, 0, 0, 0))
    joints += joint("WeldJoint", "neck",
                    ("torso_neck", "torso", (0.0, 0.62, 0.0), (0.0, 0.1, 0.0)),
                    ("head_neck", "head", (0.0, -0.02, 0.0), (0.0, 0.0, 0.0)), [])
    end_bodies = text.index("</objects>", text.index("<BodySet"))
    text = text[:end_bodies] + bodies + "\t\t\t" + text[end_bodies:]
    end_joints = text.index("</objects>", text.index("<JointSet"))
    text = text[:end_joints] + joints + "\t\t\t" + text[end_joints:]
    out = os.path.join(HERE, "full_body.osim")
    open(out, "w").write(text)
    import opensim as osim
    osim.Logger.setLevelString("error")
    model = osim.Model(out)
    model.initSystem()
    print(out, model.getNumCoordinates(), "coordinates")


if __name__ == "__main__":
    main()
