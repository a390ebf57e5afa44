//! VTK XML unstructured grids (`.vtu`) as ParaView's reader opens them: each
//! array inline in VTK's `binary` format (base64 of a UInt64 byte count, then
//! the little-endian values, uncompressed). Only what `simulate --vtk` needs;
//! a writer of our own because the crates that write VTK pull in parsers we
//! never use (vtkio 0.6: nom 3 and quick-xml 0.22, both rejected by future Rust).

use base64::engine::general_purpose::STANDARD;
use base64::Engine as _;
use std::fmt::Write as _;

/// VTK's code of a cell's shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum CellType {
    /// One point.
    Vertex = 1,
    /// Four points in order around the face.
    Quad = 9,
}

/// The values of a point or cell array, in VTK's scalar types.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    Int32(Vec<i32>),
    Float64(Vec<f64>),
}

impl Values {
    fn type_name(&self) -> &'static str {
        match self {
            Values::Int32(_) => "Int32",
            Values::Float64(_) => "Float64",
        }
    }

    fn base64(&self) -> String {
        match self {
            Values::Int32(v) => encode(v, i32::to_le_bytes),
            Values::Float64(v) => encode(v, f64::to_le_bytes),
        }
    }
}

/// The byte count as a UInt64, then the values, all little-endian, in base64.
fn encode<const N: usize, T: Copy>(values: &[T], le: impl Fn(T) -> [u8; N]) -> String {
    let mut bytes = Vec::with_capacity(8 + N * values.len());
    bytes.extend(((N * values.len()) as u64).to_le_bytes());
    values.iter().for_each(|&v| bytes.extend(le(v)));
    STANDARD.encode(bytes)
}

/// What an array is to a viewer: VTK's active scalars and vectors are the
/// first array of each role.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Scalars,
    Vectors,
}

/// A named array of point or cell data.
#[derive(Clone, Debug, PartialEq)]
pub struct Array {
    /// A plain name (written into an attribute unescaped).
    pub name: &'static str,
    pub role: Role,
    pub values: Values,
}

impl Array {
    /// One value per point or cell.
    pub fn scalars(name: &'static str, values: Values) -> Array {
        Array { name, role: Role::Scalars, values }
    }

    /// x, y, z per point or cell.
    pub fn vectors(name: &'static str, values: Vec<f64>) -> Array {
        Array { name, role: Role::Vectors, values: Values::Float64(values) }
    }

    fn components(&self) -> u8 {
        match self.role {
            Role::Scalars => 1,
            Role::Vectors => 3,
        }
    }
}

/// One piece of an unstructured grid.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Grid {
    /// x, y, z of each point.
    pub points: Vec<f64>,
    /// The point indices of every cell, one cell after the other.
    pub connectivity: Vec<u64>,
    /// Where each cell's indices end in `connectivity`.
    pub offsets: Vec<u64>,
    pub types: Vec<CellType>,
    pub point_data: Vec<Array>,
    pub cell_data: Vec<Array>,
}

impl Grid {
    /// The `.vtu` file. The `Piece` also carries the zero counts of lines,
    /// strips, polygons and vertices, which VTK ignores for this type: the
    /// files stay byte for byte those vtkio wrote before.
    pub fn to_xml(&self) -> String {
        let mut xml = String::from(
            "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" \
             header_type=\"UInt64\"><UnstructuredGrid>",
        );
        let _ = write!(
            xml,
            "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" \
             NumberOfPolys=\"0\" NumberOfVerts=\"0\">",
            self.points.len() / 3,
            self.types.len()
        );
        attributes(&mut xml, "PointData", &self.point_data);
        attributes(&mut xml, "CellData", &self.cell_data);
        xml.push_str("<Points>");
        data_array(&mut xml, "Float64", None, 3, &encode(&self.points, f64::to_le_bytes));
        xml.push_str("</Points><Cells>");
        data_array(
            &mut xml,
            "UInt64",
            Some("connectivity"),
            1,
            &encode(&self.connectivity, u64::to_le_bytes),
        );
        data_array(&mut xml, "UInt64", Some("offsets"), 1, &encode(&self.offsets, u64::to_le_bytes));
        let types: Vec<u8> = self.types.iter().map(|&t| t as u8).collect();
        data_array(&mut xml, "UInt8", Some("types"), 1, &encode(&types, u8::to_le_bytes));
        xml.push_str("</Cells></Piece></UnstructuredGrid></VTKFile>");
        xml
    }
}

/// `<PointData>` or `<CellData>`, naming the active scalars and vectors.
fn attributes(xml: &mut String, tag: &str, arrays: &[Array]) {
    let _ = write!(xml, "<{tag}");
    for (role, key) in [(Role::Scalars, "Scalars"), (Role::Vectors, "Vectors")] {
        if let Some(a) = arrays.iter().find(|a| a.role == role) {
            let _ = write!(xml, " {key}=\"{}\"", a.name);
        }
    }
    xml.push('>');
    for a in arrays {
        data_array(xml, a.values.type_name(), Some(a.name), a.components(), &a.values.base64());
    }
    let _ = write!(xml, "</{tag}>");
}

fn data_array(xml: &mut String, ty: &str, name: Option<&str>, components: u8, base64: &str) {
    let _ = write!(xml, "<DataArray type=\"{ty}\"");
    if let Some(name) = name {
        let _ = write!(xml, " Name=\"{name}\"");
    }
    let _ = write!(xml, " format=\"binary\" NumberOfComponents=\"{components}\">{base64}</DataArray>");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_are_a_byte_count_then_little_endian_values_in_base64() {
        // 4 as a UInt64, then 1 as an Int32.
        assert_eq!(Values::Int32(vec![1]).base64(), STANDARD.encode([4, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0]));
        assert_eq!(encode::<1, u8>(&[], u8::to_le_bytes), "AAAAAAAAAAA=");
    }

    #[test]
    fn the_first_array_of_each_role_is_the_active_one() {
        let grid = Grid {
            points: vec![0.0; 3],
            connectivity: vec![0],
            offsets: vec![1],
            types: vec![CellType::Vertex],
            point_data: vec![
                Array::scalars("a", Values::Int32(vec![0])),
                Array::vectors("v", vec![0.0; 3]),
                Array::scalars("b", Values::Float64(vec![0.0])),
            ],
            cell_data: vec![],
        };
        let xml = grid.to_xml();
        assert!(xml.contains("<Piece NumberOfPoints=\"1\" NumberOfCells=\"1\""), "{xml}");
        assert!(xml.contains("<PointData Scalars=\"a\" Vectors=\"v\">"), "{xml}");
        assert!(xml.contains("<CellData></CellData>"), "{xml}");
        assert!(xml.contains("Name=\"v\" format=\"binary\" NumberOfComponents=\"3\""), "{xml}");
    }
}
