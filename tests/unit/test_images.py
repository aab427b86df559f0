"""Image validation: every kind of bad file is rejected with a one-line reason, good files get canonical pixels."""

from __future__ import annotations

import hashlib
import io
import os
import struct
import warnings
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageFile

from curation import images
from curation.errors import CurationError
from curation.images import (
    ImageInfo,
    ImageRejected,
    encode_for_export,
    inspect_image,
    load_display_image,
    write_display_copy,
)
from tests.fixtures.nasty_images import (
    BOMB_SIZE,
    DUPLICATES,
    EXIF_MARK_COLOUR,
    EXIF_MARK_SIDE,
    EXIF_STORED_SIZE,
    EXPECTED_OUTCOMES,
    GOOD_SIZE,
    SIXTEEN_BIT_SIZE,
    UNICODE_NAME,
    make_nasty_images,
)


@pytest.fixture(scope="module")
def nasty(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, str | None]]:
    directory = tmp_path_factory.mktemp("nasty")
    return directory, make_nasty_images(directory)


@pytest.fixture(scope="module")
def folder(nasty: tuple[Path, dict[str, str | None]]) -> Path:
    return nasty[0]


def _encoded(image: Image.Image, fmt: str, **options: object) -> bytes:
    buffer = io.BytesIO()
    image.save(buffer, fmt, **options)
    return buffer.getvalue()


def _close(a: tuple[int, ...], b: tuple[int, ...], tolerance: int) -> bool:
    return all(abs(x - y) <= tolerance for x, y in zip(a, b, strict=True))


# ------------------------------------------------------------------------------------------ the fixture set


@pytest.mark.parametrize("name", sorted(EXPECTED_OUTCOMES))
def test_each_fixture_file_gets_its_outcome(nasty: tuple[Path, dict[str, str | None]], name: str) -> None:
    directory, expected = nasty
    if name not in expected:
        pytest.skip("symbolic links cannot be created here")
    keyword = expected[name]
    if keyword is None:
        info = inspect_image(directory / name)
        assert isinstance(info, ImageInfo)
        assert info.sha256 == hashlib.sha256((directory / name).read_bytes()).hexdigest()
    else:
        with pytest.raises(ImageRejected) as caught:
            inspect_image(directory / name)
        reason = str(caught.value)
        assert keyword in reason
        assert reason == caught.value.reason
        assert "\n" not in reason and reason.strip() == reason


def test_the_mapping_lists_every_generated_file(nasty: tuple[Path, dict[str, str | None]]) -> None:
    directory, expected = nasty
    on_disk = {p.relative_to(directory).as_posix() for p in directory.rglob("*") if p.is_file() or p.is_symlink()}
    assert on_disk == set(expected)


def test_generation_is_deterministic(tmp_path: Path, folder: Path) -> None:
    make_nasty_images(tmp_path)
    for name in ("good_rgb.jpg", "exif_rotated.jpg", "bomb.png", UNICODE_NAME):
        assert (tmp_path / name).read_bytes() == (folder / name).read_bytes()


def test_a_duplicate_is_accepted_with_the_same_hash(folder: Path) -> None:
    for copy, original in DUPLICATES.items():
        assert (folder / copy).read_bytes() == (folder / original).read_bytes()
        assert inspect_image(folder / copy).sha256 == inspect_image(folder / original).sha256


def test_good_jpeg_is_described(folder: Path) -> None:
    info = inspect_image(folder / "good_rgb.jpg")
    assert (info.width, info.height) == GOOD_SIZE
    assert (info.format, info.mode, info.extension, info.notes) == ("JPEG", "RGB", ".jpg", ())


def test_unicode_file_name_is_read(folder: Path) -> None:
    assert inspect_image(folder / UNICODE_NAME).format == "JPEG"


def test_a_lying_extension_reports_the_real_format(folder: Path) -> None:
    info = inspect_image(folder / "lying_extension.jpg")
    assert (info.format, info.extension) == ("PNG", ".png")
    assert any("PNG" in note and ".jpg" in note for note in info.notes)


# ---------------------------------------------------------------------------------- display normalisation


def test_exif_orientation_swaps_dimensions_and_turns_the_pixels(folder: Path) -> None:
    info = inspect_image(folder / "exif_rotated.jpg")
    stored_width, stored_height = EXIF_STORED_SIZE
    assert (info.width, info.height) == (stored_height, stored_width)
    assert "EXIF orientation 6 applied for display" in info.notes

    display = load_display_image(folder / "exif_rotated.jpg")
    assert display.size == (stored_height, stored_width)
    inside = EXIF_MARK_SIDE // 2
    # Orientation 6 = turn 90° clockwise: the stored top-left corner becomes the top-right one.
    assert _close(display.getpixel((display.width - 1 - inside, inside)), EXIF_MARK_COLOUR, 40)
    assert not _close(display.getpixel((inside, inside)), EXIF_MARK_COLOUR, 40)
    assert not _close(
        display.getpixel((display.width - 1 - inside, display.height - 1 - inside)), EXIF_MARK_COLOUR, 40
    )


def test_cmyk_is_displayed_as_rgb(folder: Path) -> None:
    info = inspect_image(folder / "cmyk.jpg")
    assert info.mode == "CMYK"
    assert "CMYK converted to RGB for display" in info.notes
    display = load_display_image(folder / "cmyk.jpg")
    assert display.mode == "RGB"
    red, green, blue = display.getpixel((10, 10))
    assert red > 200 and green < 60 and blue < 60


def test_sixteen_bit_is_scaled_not_clipped(folder: Path) -> None:
    info = inspect_image(folder / "sixteen_bit.png")
    assert info.mode == "I;16"
    assert "16-bit reduced to 8-bit for display" in info.notes
    display = load_display_image(folder / "sixteen_bit.png")
    assert display.mode == "RGB" and display.size == SIXTEEN_BIT_SIZE
    width = display.width
    assert display.getpixel((0, 0)) == (0, 0, 0)
    assert display.getpixel((width - 1, 0)) == (255, 255, 255)
    # Pillow's own convert("L") clips every value above 255 to white; a faithful reduction keeps the ramp.
    assert _close(display.getpixel((width // 2, 0)), (128, 128, 128), 2)


@pytest.mark.parametrize(("low", "high"), [(0, 65535), (-1000, 3000)])
def test_32_bit_integer_tiff_is_mapped_to_the_full_grey_range(tmp_path: Path, low: int, high: int) -> None:
    path = tmp_path / "depth.tif"
    ramp = np.linspace(low, high, 64).round().astype(np.int32)
    path.write_bytes(_encoded(Image.fromarray(np.tile(ramp, (4, 1))), "TIFF"))
    info = inspect_image(path)
    assert info.mode == "I"
    assert "32-bit reduced to 8-bit for display" in info.notes
    display = load_display_image(path)
    assert display.getpixel((0, 0)) == (0, 0, 0)
    assert display.getpixel((63, 0)) == (255, 255, 255)
    assert 100 < display.getpixel((32, 0))[0] < 155


def test_sixteen_bit_rgb_png_is_noted(tmp_path: Path) -> None:
    # Pillow opens 16-bit RGB PNGs as 8-bit "RGB" silently; the note and the export must still know.
    def chunk(kind: bytes, payload: bytes) -> bytes:
        return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload))

    row = b"\x00" + b"\xff\xff\x80\x00\x00\x00" * 4
    png = (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", struct.pack(">IIBBBBB", 4, 4, 16, 2, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(row * 4))
        + chunk(b"IEND", b"")
    )
    path = tmp_path / "deep.png"
    path.write_bytes(png)
    info = inspect_image(path)
    assert info.mode == "RGB"
    assert "16-bit reduced to 8-bit for display" in info.notes
    assert load_display_image(path).getpixel((0, 0)) == (255, 128, 0)
    payload, _ = encode_for_export(path)
    assert payload != png


def test_transparency_is_flattened_onto_white(folder: Path) -> None:
    display = load_display_image(folder / "transparent.png")
    assert display.mode == "RGB"
    assert display.getpixel((16, 0)) == (255, 255, 255)  # fully transparent row
    assert display.getpixel((16, 31)) != (255, 255, 255)  # opaque row keeps its colour


def test_multi_picture_jpeg_uses_the_primary_image(tmp_path: Path) -> None:
    path = tmp_path / "stereo.jpg"
    first, second = Image.new("RGB", (20, 10), (0, 200, 0)), Image.new("RGB", (20, 10), (200, 0, 0))
    path.write_bytes(_encoded(first, "MPO", save_all=True, append_images=[second]))
    info = inspect_image(path)
    assert (info.format, info.extension, (info.width, info.height)) == ("JPEG", ".jpg", (20, 10))
    assert any("multi-picture" in note for note in info.notes)
    assert _close(load_display_image(path).getpixel((5, 5)), (0, 200, 0), 20)


@pytest.mark.parametrize(
    ("fmt", "extension", "mode"),
    [
        ("JPEG", ".jpg", "RGB"),
        ("PNG", ".png", "P"),
        ("WEBP", ".webp", "RGB"),
        ("BMP", ".bmp", "L"),
        ("TIFF", ".tif", "YCbCr"),
    ],
)
def test_every_supported_format_and_a_mix_of_modes(tmp_path: Path, fmt: str, extension: str, mode: str) -> None:
    path = tmp_path / f"frame{extension}"
    path.write_bytes(_encoded(Image.new("RGB", (30, 20), (10, 120, 230)).convert(mode), fmt))
    info = inspect_image(path)
    assert (info.format, info.extension, info.width, info.height) == (fmt, extension, 30, 20)
    assert load_display_image(path).mode == "RGB"


# ------------------------------------------------------------------------------------------------ rejections


@pytest.mark.parametrize("fmt", ["JPEG", "PNG", "WEBP", "BMP", "TIFF"])
@pytest.mark.parametrize("load_truncated", [False, True])
def test_truncation_is_caught_whatever_pillow_is_told(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, fmt: str, load_truncated: bool
) -> None:
    monkeypatch.setattr(ImageFile, "LOAD_TRUNCATED_IMAGES", load_truncated)
    noise = Image.effect_noise((96, 64), 64).convert("RGB")
    whole = _encoded(noise, fmt)
    path = tmp_path / "cut.img"
    path.write_bytes(whole[: len(whole) * 3 // 4])
    with pytest.raises(ImageRejected, match="truncated"):
        inspect_image(path)


def test_corrupt_png_crc_is_rejected(tmp_path: Path, folder: Path) -> None:
    data = bytearray((folder / "good.png").read_bytes())
    data[40] ^= 0xFF  # inside the first chunk after IHDR
    path = tmp_path / "flipped.png"
    path.write_bytes(bytes(data))
    with pytest.raises(ImageRejected, match="corrupt PNG"):
        inspect_image(path)


def test_bomb_is_rejected_from_the_header_without_decoding(folder: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    limit_before = Image.MAX_IMAGE_PIXELS
    filters_before = list(warnings.filters)

    def no_decoding(self: ImageFile.ImageFile) -> None:
        raise AssertionError("the bomb was decoded")

    monkeypatch.setattr(ImageFile.ImageFile, "load", no_decoding)
    width, height = BOMB_SIZE
    with pytest.raises(ImageRejected) as caught:
        inspect_image(folder / "bomb.png")
    assert str(caught.value) == f"decompression bomb: {width}x{height} pixels exceeds the limit of 40000000"
    with pytest.raises(ImageRejected, match="decompression bomb"):
        load_display_image(folder / "bomb.png")
    assert limit_before == Image.MAX_IMAGE_PIXELS
    assert warnings.filters == filters_before


def test_the_pixel_limit_is_the_callers_not_pillows(folder: Path) -> None:
    width, height = GOOD_SIZE
    with pytest.raises(ImageRejected, match=f"{width}x{height} pixels exceeds the limit of 3000"):
        inspect_image(folder / "good_rgb.jpg", max_pixels=3000)
    assert inspect_image(folder / "good_rgb.jpg", max_pixels=width * height).width == width


def test_a_webp_bomb_is_refused_before_pillow_allocates_the_canvas(tmp_path: Path) -> None:
    small = _encoded(Image.new("RGB", (16, 16)), "WEBP", lossless=True)
    assert small[12:16] == b"VP8L"
    bits = (16383 - 1) | ((16383 - 1) << 14)  # the header claims the largest WebP canvas
    path = tmp_path / "huge.webp"
    path.write_bytes(small[:21] + bits.to_bytes(4, "little") + small[25:])
    with pytest.raises(ImageRejected, match="decompression bomb: 16383x16383"):
        inspect_image(path)


def test_unreadable_paths(tmp_path: Path) -> None:
    with pytest.raises(ImageRejected, match="unreadable: is a directory"):
        inspect_image(tmp_path)
    with pytest.raises(ImageRejected, match="unreadable: no such file"):
        inspect_image(tmp_path / "gone.jpg")
    if hasattr(os, "mkfifo"):  # would block forever if read
        os.mkfifo(tmp_path / "pipe.jpg")
        with pytest.raises(ImageRejected, match="unreadable: not a regular file"):
            inspect_image(tmp_path / "pipe.jpg")


def test_permission_denied_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Tests may run as root, where chmod does not stop reading; simulate the operating system's refusal.
    path = tmp_path / "locked.jpg"
    path.write_bytes(b"\xff\xd8\xff")

    def refuse(self: Path) -> bytes:
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "read_bytes", refuse)
    with pytest.raises(ImageRejected) as caught:
        inspect_image(path)
    assert str(caught.value) == "unreadable: permission denied"


@pytest.mark.parametrize(
    ("payload", "reason"),
    [
        (b"%PDF-1.7\n%\xe2\xe3\xcf\xd3\n1 0 obj", "not an image (application/pdf?)"),
        (b"<!DOCTYPE html><html><body>404</body></html>", "not an image (text/html?)"),
        (b"\x00\x00\x00\x18ftypheic\x00\x00\x00\x00mif1heic" + b"\x00" * 32, "unsupported format HEIF"),
        (b'<?xml version="1.0"?><svg xmlns="http://www.w3.org/2000/svg"/>', "unsupported format SVG"),
        (bytes(range(256)) * 4, "not an image (application/octet-stream?)"),
        (b"\xff\xd8\xff\xe0 header only", "truncated"),
    ],
)
def test_non_images_are_named(tmp_path: Path, payload: bytes, reason: str) -> None:
    path = tmp_path / "photo.jpg"
    path.write_bytes(payload)
    with pytest.raises(ImageRejected) as caught:
        inspect_image(path)
    assert reason in str(caught.value)


def test_rejection_is_a_curation_error_with_a_one_line_reason() -> None:
    error = ImageRejected("truncated or corrupt PNG: broken\nchunk")
    assert isinstance(error, CurationError)
    assert str(error) == error.reason == "truncated or corrupt PNG: broken chunk"


# ---------------------------------------------------------------------------------------- derived outputs


def test_display_copy_respects_max_side_and_aspect(tmp_path: Path, folder: Path) -> None:
    out = tmp_path / "display" / "good.jpg"
    write_display_copy(folder / "good_rgb.jpg", out, max_side=32)
    with Image.open(out) as copy:
        assert copy.format == "JPEG" and copy.mode == "RGB"
        assert copy.size == (32, 24)
    write_display_copy(folder / "exif_rotated.jpg", out, max_side=30)
    with Image.open(out) as copy:
        assert copy.size == (20, 30)  # oriented, then fitted
    assert [p.name for p in out.parent.iterdir()] == ["good.jpg"]  # no temporary file left behind


def test_display_copy_never_enlarges(tmp_path: Path, folder: Path) -> None:
    out = tmp_path / "big.jpg"
    write_display_copy(folder / "good_rgb.jpg", out, max_side=1280)
    with Image.open(out) as copy:
        assert copy.size == GOOD_SIZE


def test_failed_display_copy_keeps_the_previous_one(
    tmp_path: Path, folder: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "copy.jpg"
    out.write_bytes(b"previous")
    with pytest.raises(ImageRejected):
        write_display_copy(folder / "truncated.jpg", out)

    def crash(src: object, dst: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(images.os, "replace", crash)
    with pytest.raises(OSError, match="disk full"):
        write_display_copy(folder / "good_rgb.jpg", out)
    assert out.read_bytes() == b"previous"
    assert [p.name for p in tmp_path.iterdir()] == ["copy.jpg"]


def test_export_keeps_plain_originals_byte_for_byte(folder: Path) -> None:
    for name, extension in (("good_rgb.jpg", ".jpg"), ("good.png", ".png"), ("lying_extension.jpg", ".png")):
        assert encode_for_export(folder / name) == ((folder / name).read_bytes(), extension)


@pytest.mark.parametrize(
    ("name", "fmt", "extension"),
    [
        ("cmyk.jpg", "JPEG", ".jpg"),
        ("exif_rotated.jpg", "JPEG", ".jpg"),
        ("sixteen_bit.png", "PNG", ".png"),
        ("transparent.png", "PNG", ".png"),
    ],
)
def test_export_reencodes_what_needs_normalising(folder: Path, name: str, fmt: str, extension: str) -> None:
    payload, got_extension = encode_for_export(folder / name)
    assert got_extension == extension
    assert payload != (folder / name).read_bytes()
    display = load_display_image(folder / name)
    with Image.open(io.BytesIO(payload)) as exported:
        assert (exported.format, exported.mode, exported.size) == (fmt, "RGB", display.size)
        assert exported.getexif().get(0x0112) in (None, 1)
        exported_pixel = exported.convert("RGB").getpixel((display.width // 2, display.height // 2))
    assert _close(exported_pixel, display.getpixel((display.width // 2, display.height // 2)), 8)


def test_rejected_files_cannot_be_exported_or_displayed(folder: Path, tmp_path: Path) -> None:
    for name in ("truncated.jpg", "zero_bytes.jpg", "animated.webp"):
        with pytest.raises(ImageRejected):
            encode_for_export(folder / name)
        with pytest.raises(ImageRejected):
            write_display_copy(folder / name, tmp_path / "x.jpg")
    assert not (tmp_path / "x.jpg").exists()
