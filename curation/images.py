"""Image validation for ingest, and the canonical display pixels used by the app and the exporters.

Hostile or broken files are the normal case at ingest, so every public function here either returns a fully
decoded, sane image or raises :class:`ImageRejected` with a one-line reason. Nothing touches Pillow's
module-global settings: the pixel limit is checked here from the header before any decoding (so a project's
``max_pixels`` is authoritative, not ``Image.MAX_IMAGE_PIXELS``), and truncation is detected from the file's own
structure, so the result does not depend on whether some other code enabled ``ImageFile.LOAD_TRUNCATED_IMAGES``.

Media files are stored by the sha256 of their bytes and never modified; orientation, colour space and bit depth
are only normalised in the pixels returned by :func:`load_display_image` (and in exports).
"""

from __future__ import annotations

import hashlib
import io
import os
import stat
import tempfile
import warnings
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np
from PIL import Image, ImageFile, TiffImagePlugin

from curation.errors import CurationError

DEFAULT_MAX_PIXELS = 40_000_000

SUPPORTED_FORMATS = ("JPEG", "PNG", "WEBP", "BMP", "TIFF")
SUPPORTED_MODES = frozenset(
    {"1", "L", "LA", "P", "PA", "RGB", "RGBA", "CMYK", "YCbCr", "I;16", "I;16B", "I;16L", "I;16N", "I"}
)
CANONICAL_EXTENSIONS = MappingProxyType(
    {"JPEG": ".jpg", "PNG": ".png", "WEBP": ".webp", "BMP": ".bmp", "TIFF": ".tif"}
)
_KNOWN_EXTENSIONS = MappingProxyType(
    {
        "JPEG": frozenset({".jpg", ".jpeg", ".jpe", ".jfif"}),
        "PNG": frozenset({".png"}),
        "WEBP": frozenset({".webp"}),
        "BMP": frozenset({".bmp", ".dib"}),
        "TIFF": frozenset({".tif", ".tiff"}),
    }
)
_SIXTEEN_BIT_MODES = frozenset({"I;16", "I;16B", "I;16L", "I;16N"})
_EXIF_ORIENTATION = 0x0112
_TRANSPOSE_FOR_ORIENTATION = MappingProxyType(
    {
        2: Image.Transpose.FLIP_LEFT_RIGHT,
        3: Image.Transpose.ROTATE_180,
        4: Image.Transpose.FLIP_TOP_BOTTOM,
        5: Image.Transpose.TRANSPOSE,
        6: Image.Transpose.ROTATE_270,
        7: Image.Transpose.TRANSVERSE,
        8: Image.Transpose.ROTATE_90,
    }
)
# Content sniffing for files no Pillow plugin recognises: only to make the rejection reason helpful.
_MAGIC_TYPES = (
    (b"%PDF", "application/pdf"),
    (b"PK\x03\x04", "application/zip"),
    (b"\x1f\x8b", "application/gzip"),
    (b"7z\xbc\xaf\x27\x1c", "application/x-7z-compressed"),
    (b"RIFF", "application/x-riff"),
    (b"\x1a\x45\xdf\xa3", "video/webm"),
)
_HEIF_BRANDS = frozenset({b"heic", b"heix", b"hevc", b"hevx", b"heim", b"heis", b"mif1", b"msf1"})

_Factory = Callable[[io.BytesIO, str], ImageFile.ImageFile]


class ImageRejected(CurationError):
    """A file that cannot be ingested or displayed; ``reason`` is one human-readable line."""

    def __init__(self, reason: str) -> None:
        self.reason = " ".join(str(reason).split())
        super().__init__(self.reason)


@dataclass(frozen=True)
class ImageInfo:
    """A file that passed validation. Width and height are as displayed (after the EXIF orientation)."""

    sha256: str
    width: int
    height: int
    format: str
    mode: str
    notes: tuple[str, ...]
    extension: str


@dataclass(frozen=True)
class _Decoded:
    image: ImageFile.ImageFile  # fully loaded
    format: str  # one of SUPPORTED_FORMATS (an MPO is reported as the JPEG it also is)
    bits_per_sample: int  # as stored in the file, before Pillow's own reduction
    notes: tuple[str, ...]


def inspect_image(path: Path, max_pixels: int = DEFAULT_MAX_PIXELS) -> ImageInfo:
    """Validate one file completely (header, size limit, full decode) and describe it; raises ImageRejected."""
    path = Path(path)
    data = _read_file(path)
    decoded = _decode(data, max_pixels)
    display, display_notes = _display_pixels(decoded)
    notes = list(display_notes) + list(decoded.notes)
    suffix = path.suffix.lower()
    if suffix and suffix not in _KNOWN_EXTENSIONS[decoded.format]:
        notes.append(f"content is {decoded.format} although the name ends in {suffix}")
    return ImageInfo(
        sha256=hashlib.sha256(data).hexdigest(),
        width=display.width,
        height=display.height,
        format=decoded.format,
        mode=decoded.image.mode,
        notes=tuple(notes),
        extension=CANONICAL_EXTENSIONS[decoded.format],
    )


def load_display_image(path: Path, *, max_pixels: int = DEFAULT_MAX_PIXELS) -> Image.Image:
    """The canonical pixels for display and export: RGB, 8-bit, EXIF orientation applied, alpha on white."""
    return _display_pixels(_decode(_read_file(Path(path)), max_pixels))[0]


def write_display_copy(
    src: Path, dst: Path, max_side: int = 1280, quality: int = 85, *, max_pixels: int = DEFAULT_MAX_PIXELS
) -> None:
    """Write a JPEG no larger than ``max_side`` on its longest side; readers never see a partial file."""
    if max_side < 1:
        raise ValueError(f"max_side must be at least 1, not {max_side}")
    data = _read_file(Path(src))
    plain_header = _plain_header(data)
    if plain_header is not None and plain_header[0] == ".jpg" and max(plain_header[1:]) <= max_side:
        _write_atomically(Path(dst), data)  # already a small, canonical JPEG: no need to re-encode
        return
    image = _display_pixels(_decode(data, max_pixels))[0]
    image.thumbnail((max_side, max_side), Image.Resampling.LANCZOS)
    buffer = io.BytesIO()
    image.save(buffer, "JPEG", quality=quality)
    _write_atomically(Path(dst), buffer.getvalue())


def encode_for_export(path: Path, *, max_pixels: int = DEFAULT_MAX_PIXELS) -> tuple[bytes, str]:
    """Bytes and extension to embed in an export.

    The original bytes when they already decode, everywhere, to the canonical display pixels (a plain 8-bit
    RGB or greyscale JPEG or PNG with nothing to rotate, flatten or convert); otherwise the display pixels
    re-encoded: JPEG quality 95 for JPEG sources (already lossy), PNG for everything else (lossless).
    """
    data = _read_file(Path(path))
    plain_header = _plain_header(data)
    if plain_header is not None:
        return data, plain_header[0]
    decoded = _decode(data, max_pixels)
    display, display_notes = _display_pixels(decoded)
    plain = (
        decoded.format in {"JPEG", "PNG"}
        and decoded.image.format != "MPO"
        and decoded.image.mode in {"RGB", "L"}
        and not display_notes
    )
    if plain:
        return data, CANONICAL_EXTENSIONS[decoded.format]
    buffer = io.BytesIO()
    icc = decoded.image.info.get("icc_profile") if decoded.image.mode in {"RGB", "RGBA"} else None
    if decoded.format == "JPEG":
        display.save(buffer, "JPEG", quality=95, icc_profile=icc)
        return buffer.getvalue(), ".jpg"
    display.save(buffer, "PNG", icc_profile=icc)
    return buffer.getvalue(), ".png"


def _plain_header(data: bytes) -> tuple[str, int, int] | None:
    """(extension, width, height) when the header and the file structure alone show the bytes are already
    canonical (an intact 8-bit RGB or grey JPEG or PNG, one frame, no transparency, nothing to rotate) — the
    common case, answered without decoding pixels. None means "decode to decide"."""
    try:
        with Image.open(io.BytesIO(data)) as header:
            fmt = header.format
            if fmt not in {"JPEG", "PNG"} or header.mode not in {"RGB", "L"}:
                return None
            if getattr(header, "n_frames", 1) != 1 or "transparency" in header.info:
                return None
            if fmt == "PNG" and (len(data) < 25 or data[24] != 8):  # IHDR bit depth
                return None
            if header.getexif().get(_EXIF_ORIENTATION) not in (None, 1):
                return None
            if _structural_problem(fmt, data, header) is not None:
                return None
            return CANONICAL_EXTENSIONS[fmt], header.width, header.height
    except Exception:  # anything unusual takes the full decoding path
        return None


# --------------------------------------------------------------------------------------------------- reading


def _read_file(path: Path) -> bytes:
    """All bytes of a regular file, read once; anything else is a one-line rejection."""
    try:
        info = path.stat()
        if stat.S_ISDIR(info.st_mode):
            raise ImageRejected("unreadable: is a directory")
        if not stat.S_ISREG(info.st_mode):  # a FIFO or device would block or never end
            raise ImageRejected("unreadable: not a regular file")
        data = path.read_bytes()
    except OSError as e:
        raise ImageRejected(_unreadable_reason(path, e)) from e
    if not data:
        raise ImageRejected("zero-byte file")
    return data


def _unreadable_reason(path: Path, error: OSError) -> str:
    if isinstance(error, FileNotFoundError):
        return "unreadable: broken symbolic link" if path.is_symlink() else "unreadable: no such file"
    if isinstance(error, PermissionError):
        return "unreadable: permission denied"
    if isinstance(error, IsADirectoryError):
        return "unreadable: is a directory"
    return f"unreadable: {error.strerror or error}"


# -------------------------------------------------------------------------------------------------- decoding


def _decode(data: bytes, max_pixels: int) -> _Decoded:
    """Identify, check limits and structure, ``verify()``, then re-open and fully ``load()``."""
    with warnings.catch_warnings():
        # Pillow's own (module-global) limit still applies inside a few plugins; make it fail, not warn.
        warnings.simplefilter("error", Image.DecompressionBombWarning)
        fmt = "image"
        try:
            fmt, factory, header = _open_header(data, max_pixels)
            _check_header(fmt, header, max_pixels)
            truncation = _structural_problem(fmt, data, header)
            if truncation:
                raise ImageRejected(truncation)
            bits = _bits_per_sample(fmt, data, header)
            header.verify()
            image = factory(io.BytesIO(data), "")
            image.load()
        except ImageRejected:
            raise
        except (Image.DecompressionBombError, Image.DecompressionBombWarning) as e:
            raise ImageRejected(f"decompression bomb: {e}") from e
        except MemoryError as e:
            raise ImageRejected(f"{fmt} too large to decode in memory") from e
        except Exception as e:  # Pillow raises many types on malformed input; all mean the same here
            raise ImageRejected(f"truncated or corrupt {fmt}: {e or type(e).__name__}") from e
    notes: tuple[str, ...] = ()
    if image.format == "MPO":
        notes = (f"multi-picture JPEG: only the primary of {getattr(image, 'n_frames', 2)} images is used",)
    return _Decoded(image=image, format=fmt, bits_per_sample=bits, notes=notes)


def _open_header(data: bytes, max_pixels: int) -> tuple[str, _Factory, ImageFile.ImageFile]:
    """Parse only the header with the plugin of a supported format, bypassing ``Image.open``'s global check.

    Files no supported plugin accepts are rejected here, named as precisely as possible.
    """
    Image.init()
    prefix = data[:16]
    for fmt in SUPPORTED_FORMATS:
        registered = Image.OPEN.get(fmt)
        if registered is None:  # Pillow built without this codec
            continue
        factory, accept = registered
        accepted = accept(prefix) if accept is not None else True
        if not accepted or isinstance(accepted, str):
            continue
        if fmt == "WEBP" and (canvas := _webp_canvas_size(data)):  # Pillow's WebP "header" allocates the canvas
            _check_pixels(*canvas, max_pixels)
        try:
            return fmt, factory, factory(io.BytesIO(data), "")
        except (Image.DecompressionBombError, Image.DecompressionBombWarning, MemoryError):
            raise
        except Exception as e:
            raise ImageRejected(f"truncated or corrupt {fmt}: {e or type(e).__name__}") from e
    raise ImageRejected(_unsupported_reason(data))


def _unsupported_reason(data: bytes) -> str:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            with Image.open(io.BytesIO(data)) as other:
                return f"unsupported format {other.format}"
        except Image.DecompressionBombError as e:
            return f"decompression bomb in an unsupported format: {e}"
        except Exception:
            pass
    if data[4:8] == b"ftyp":
        return "unsupported format HEIF" if data[8:12] in _HEIF_BRANDS else "not an image (video/mp4?)"
    head = data[:4096]
    if head.lstrip().lower().startswith((b"<svg", b"<?xml")) and b"<svg" in head.lower():
        return "unsupported format SVG"
    for magic, content_type in _MAGIC_TYPES:
        if head.startswith(magic):
            return f"not an image ({content_type}?)"
    if head.lstrip().lower().startswith((b"<!doctype html", b"<html")):
        return "not an image (text/html?)"
    if b"\x00" not in head:
        try:
            head.decode("utf-8")
        except UnicodeDecodeError as e:
            if e.start < len(head) - 3:  # not merely a multi-byte character cut at the 4 KiB boundary
                return "not an image (application/octet-stream?)"
        return "not an image (text/plain?)"
    return "not an image (application/octet-stream?)"


def _check_header(fmt: str, header: ImageFile.ImageFile, max_pixels: int) -> None:
    """Size, mode and frame count: everything decidable before decoding a single pixel."""
    width, height = header.size
    _check_pixels(width, height, max_pixels)
    if width < 1 or height < 1:
        raise ImageRejected(f"corrupt {fmt}: empty {width}x{height} image")
    if header.mode not in SUPPORTED_MODES:
        raise ImageRejected(f"unsupported image mode {header.mode}")
    frames = getattr(header, "n_frames", 1)
    if frames > 1 and header.format != "MPO":
        raise ImageRejected(f"animated or multi-frame {fmt} ({frames} frames) is not supported")


def _check_pixels(width: int, height: int, max_pixels: int) -> None:
    if width * height > max_pixels:
        raise ImageRejected(f"decompression bomb: {width}x{height} pixels exceeds the limit of {max_pixels}")


def _webp_canvas_size(data: bytes) -> tuple[int, int] | None:
    """The canvas size declared in a WebP header (simple lossy, lossless or extended), without decoding."""
    chunk = data[12:16]
    if chunk == b"VP8 " and len(data) >= 30 and data[23:26] == b"\x9d\x01\x2a":
        return int.from_bytes(data[26:28], "little") & 0x3FFF, int.from_bytes(data[28:30], "little") & 0x3FFF
    if chunk == b"VP8L" and len(data) >= 25 and data[20] == 0x2F:
        bits = int.from_bytes(data[21:25], "little")
        return (bits & 0x3FFF) + 1, ((bits >> 14) & 0x3FFF) + 1
    if chunk == b"VP8X" and len(data) >= 30:
        return int.from_bytes(data[24:27], "little") + 1, int.from_bytes(data[27:30], "little") + 1
    return None


def _structural_problem(fmt: str, data: bytes, header: ImageFile.ImageFile) -> str | None:
    """Why the file is cut short or damaged, judged from its own structure (not from Pillow's settings)."""
    if fmt == "JPEG":
        return None if _jpeg_has_end(data) else "truncated JPEG: no end-of-image marker after the scan data"
    if fmt == "PNG":
        return _png_problem(data)
    if fmt == "WEBP":
        declared = int.from_bytes(data[4:8], "little") + 8
        return f"truncated WEBP: {len(data)} of {declared} bytes" if declared > len(data) else None
    needed = _bytes_needed_for_pixels(header)
    if needed > len(data):
        return f"truncated {fmt}: pixel data needs {needed} bytes, the file has {len(data)}"
    return None


def _jpeg_has_end(data: bytes) -> bool:
    """Walk the marker segments to the first scan; an intact JPEG has an EOI marker after it."""
    pos = 2
    while pos + 4 <= len(data):
        if data[pos] != 0xFF:  # garbage between segments: libjpeg skips it too
            pos += 1
            continue
        marker = data[pos + 1]
        if marker == 0xFF or 0xD0 <= marker <= 0xD8 or marker == 0x01:  # fill byte or stand-alone marker
            pos += 1 if marker == 0xFF else 2
            continue
        if marker == 0xDA:
            return data.find(b"\xff\xd9", pos) != -1
        if marker == 0xD9:
            return False
        pos += 2 + int.from_bytes(data[pos + 2 : pos + 4], "big")
    return False


def _png_problem(data: bytes) -> str | None:
    """Every chunk complete with a matching CRC, up to IEND."""
    pos = 8
    while pos + 12 <= len(data):
        length = int.from_bytes(data[pos : pos + 4], "big")
        chunk_type = data[pos + 4 : pos + 8]
        end = pos + 12 + length
        name = chunk_type.decode("latin-1")
        if end > len(data):
            return f"truncated PNG: file ends inside the {name} chunk"
        if zlib.crc32(data[pos + 4 : end - 4]) != int.from_bytes(data[end - 4 : end], "big"):
            return f"corrupt PNG: CRC mismatch in the {name} chunk"
        if chunk_type == b"IEND":
            return None
        pos = end
    return "truncated PNG: no IEND chunk"


def _bytes_needed_for_pixels(header: ImageFile.ImageFile) -> int:
    """Where the stored pixel data ends, for the formats that say so up front (TIFF strips/tiles, raw BMP)."""
    needed = 0
    if isinstance(header, TiffImagePlugin.TiffImageFile):
        for offsets_tag, counts_tag in ((273, 279), (324, 325)):  # strips, tiles
            offsets = _tag_integers(header, offsets_tag)
            counts = _tag_integers(header, counts_tag)
            needed = max([needed, *(o + c for o, c in zip(offsets, counts, strict=False))])
        return needed
    for tile in header.tile:
        if tile.codec_name == "raw" and tile.extents and isinstance(tile.args, tuple) and len(tile.args) >= 2:
            stride = int(tile.args[1])
            needed = max(needed, tile.offset + stride * (tile.extents[3] - tile.extents[1]))
    return needed


def _tag_integers(tiff: TiffImagePlugin.TiffImageFile, tag: int) -> tuple[int, ...]:
    value = tiff.tag_v2.get(tag)
    if value is None:
        return ()
    return tuple(int(v) for v in value) if isinstance(value, tuple | list) else (int(value),)


def _bits_per_sample(fmt: str, data: bytes, header: ImageFile.ImageFile) -> int:
    """The stored depth: Pillow silently reduces e.g. 16-bit RGB PNG/TIFF to 8-bit RGB on decode."""
    if fmt == "PNG":
        return data[24]
    if isinstance(header, TiffImagePlugin.TiffImageFile):
        return max(_tag_integers(header, 258), default=1)
    return 8


# --------------------------------------------------------------------------------------------------- display


def _display_pixels(decoded: _Decoded) -> tuple[Image.Image, tuple[str, ...]]:
    """Canonical RGB 8-bit pixels, with a note for every change that alters what a viewer sees."""
    image: Image.Image = decoded.image
    notes: list[str] = []
    orientation = _orientation(decoded.image, notes)
    mode = image.mode
    bits = decoded.bits_per_sample
    if mode in _SIXTEEN_BIT_MODES or mode == "I":
        image = _to_eight_bit(image, bits)
        stored = bits if bits > 8 else (32 if mode == "I" else 16)
        notes.append(f"{stored}-bit reduced to 8-bit for display")
    elif bits > 8:  # Pillow already dropped the low byte while decoding (16-bit RGB/RGBA)
        notes.append(f"{bits}-bit reduced to 8-bit for display")
    if mode in {"CMYK", "YCbCr"}:
        notes.append(f"{mode} converted to RGB for display")
    if mode in {"LA", "PA", "RGBA"} or "transparency" in image.info:
        rgba = image.convert("RGBA")
        if rgba.getchannel("A").getextrema() != (255, 255):
            notes.append("transparency flattened onto white for display")
        image = Image.alpha_composite(Image.new("RGBA", rgba.size, (255, 255, 255, 255)), rgba)
    image = image.convert("RGB")
    transpose = _TRANSPOSE_FOR_ORIENTATION.get(orientation) if orientation is not None else None
    if transpose is not None:
        image = image.transpose(transpose)
        notes.insert(0, f"EXIF orientation {orientation} applied for display")
    return image, tuple(notes)


def _orientation(image: Image.Image, notes: list[str]) -> int | None:
    try:
        value = image.getexif().get(_EXIF_ORIENTATION)
    except Exception:  # damaged EXIF must not make an otherwise good image unusable
        notes.append("unreadable EXIF ignored")
        return None
    return value if isinstance(value, int) else None


def _to_eight_bit(image: Image.Image, bits: int) -> Image.Image:
    """Map the stored range onto 0-255 (Pillow's own convert('L') clips at 255 instead of scaling).

    Non-negative grey within the stored depth scales by its full range (65535 → 255; 4095 → 255 for a
    12-bit TIFF); anything else (signed or 32-bit data) is stretched from its minimum to its maximum.
    """
    values = np.asarray(image).astype(np.float64)
    low, high = float(values.min()), float(values.max())
    full_scale = float(2**bits - 1) if 8 < bits < 16 else 65535.0
    if low >= 0 and high <= full_scale and (image.mode != "I" or high > 255):
        scaled = values * (255.0 / full_scale)
    elif low >= 0 and high <= 255:  # an "I" image holding 8-bit values
        scaled = values
    else:
        scaled = (values - low) * (255.0 / (high - low)) if high > low else np.zeros_like(values)
    return Image.fromarray(np.clip(np.rint(scaled), 0, 255).astype(np.uint8))


# ---------------------------------------------------------------------------------------------------- output


def _write_atomically(dst: Path, payload: bytes) -> None:
    """Temporary file in the same directory, fsync, then ``os.replace``: all or nothing under the final name."""
    dst.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(dir=dst.parent, prefix=f".{dst.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(payload)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp_name, dst)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise
