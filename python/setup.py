"""A platform wheel (py3-none-<platform>): the package is pure Python, but
it ships the native library libweirsph.so (and the FMUs), so the wheel must
not claim to be pure. The tag is py3-none because cffi's ABI mode needs no
compiled extension: any CPython 3 (or PyPy) on the platform can use it."""

from setuptools import setup
from setuptools.dist import Distribution

try:
    from setuptools.command.bdist_wheel import bdist_wheel
except ImportError:  # setuptools < 70.1
    from wheel.bdist_wheel import bdist_wheel


class PlatformWheel(bdist_wheel):
    def finalize_options(self):
        super().finalize_options()
        self.root_is_pure = False

    def get_tag(self):
        _, _, plat = super().get_tag()
        return "py3", "none", plat


class NativeDistribution(Distribution):
    """Files at the wheel's root (platlib), as for a binary package."""

    def has_ext_modules(self):
        return True


setup(cmdclass={"bdist_wheel": PlatformWheel}, distclass=NativeDistribution)
