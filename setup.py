from glob import glob

from setuptools import find_packages, setup

PACKAGE = "armaware_ros"


def data_tree(dest_root, pattern):
    """Group files matched by `pattern` into (install dir, [files]) pairs under share/."""
    groups = {}
    for path in glob(pattern, recursive=True):
        if path.endswith("/") or "__pycache__" in path:
            continue
        folder = path.rsplit("/", 1)[0]
        groups.setdefault(f"{dest_root}/{folder}", []).append(path)
    return sorted(groups.items())


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*", "bench", "bench.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        *data_tree(f"share/{PACKAGE}", "config/**/*.yaml"),
        *data_tree(f"share/{PACKAGE}", "models/**/*.*"),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="armaware_ros maintainers",
    maintainer_email="maintainers@armaware.dev",
    description="Arm-aware dexterous grasp generation as a ROS 2 service.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "grasp_server = armaware_ros.nodes.grasp_server:main",
            "fake_hardware = armaware_ros.nodes.fake_hardware:main",
            "armaware-client = armaware_ros.nodes.client:main",
            "armaware-spheres = armaware_ros.kinematics.sphere_fit:main",
            "armaware-synthesize-grasps = armaware_ros.data.synthesis:main",
            "armaware-dataset-report = armaware_ros.data.report:main",
            "armaware-render-grasp = armaware_ros.data.render_grasp:main",
            "armaware-train-grasp-model = armaware_ros.model.train:main",
            "armaware-train-evaluator = armaware_ros.model.evaluator_training:main",
            "armaware-render-clouds = armaware_ros.model.training_data:main",
            "armaware-bench = armaware_ros.evaluation.benchmark:main",
            "armaware-sweep = armaware_ros.evaluation.sweep:main",
            "armaware-case-study = armaware_ros.evaluation.case_study:main",
            "armaware-throughput = armaware_ros.evaluation.throughput:main",
            "armaware-results-report = armaware_ros.evaluation.report:main",
        ],
    },
)
